// The interface books against hand-computed sums: what the workpiece gave per window, what the
// tool booked, the conservative defect of the answered windows, the tool's Dirichlet loss.
#include <gtest/gtest.h>

#include "cosim/core/errors.hpp"
#include "cosim/coupling/interface_books.hpp"

namespace cosim::coupling {
namespace {

WorkpieceToTool sent(double heat_out, double friction) {
  WorkpieceToTool w;
  w.heat_out_of_workpiece = heat_out;
  w.friction_heat_to_tool = friction;
  return w;
}

ToolToWorkpiece answer(double heat_in, double internal_energy) {
  ToolToWorkpiece r;
  r.heat_into_tool = heat_in;
  r.tool_internal_energy = internal_energy;
  return r;
}

TEST(InterfaceBooks, DefectCountsOnlyTheAnsweredWindows) {
  InterfaceBooks books;
  books.window_sent(0, sent(2.0, 0.5));  // gives 2.5 J/m
  books.window_sent(1, sent(3.0, 1.0));  // gives 4.0 J/m, not answered yet (parallel lag)
  // The tool booked 2.25 of window 0's 2.5 and holds 100 + 2.25 J/m after it (100 before).
  books.result_taken(0, answer(2.25, 102.25));
  EXPECT_DOUBLE_EQ(books.defect(0.0), 0.25);
  EXPECT_DOUBLE_EQ(books.defect(0.25), 0.0);  // once given back, nothing left
  EXPECT_DOUBLE_EQ(books.tool_change, 2.25);
  EXPECT_DOUBLE_EQ(books.tool_dirichlet_loss, 0.0);
  books.result_taken(1, answer(3.5, 105.0));  // 0.75 J/m left through Dirichlet faces
  EXPECT_DOUBLE_EQ(books.heat_into_tool, 5.75);
  EXPECT_DOUBLE_EQ(books.tool_change, 5.0);
  EXPECT_DOUBLE_EQ(books.tool_dirichlet_loss, 0.75);
  EXPECT_DOUBLE_EQ(books.defect(0.25), 6.5 - 0.25 - 5.75);
  books.heat_returned = 0.25;
  EXPECT_DOUBLE_EQ(books.book_difference(), 5.0 + 1.5 - 0.25 - 5.75);
  EXPECT_DOUBLE_EQ(books.heat_out_of_workpiece, 5.0);
  EXPECT_DOUBLE_EQ(books.friction_heat_to_tool, 1.5);
}

TEST(InterfaceBooks, WindowsOutOfOrderAreABug) {
  InterfaceBooks books;
  EXPECT_THROW(books.window_sent(1, sent(1, 0)), InternalError);
  EXPECT_THROW(books.result_taken(0, answer(1, 1)), InternalError);
}

}  // namespace
}  // namespace cosim::coupling
