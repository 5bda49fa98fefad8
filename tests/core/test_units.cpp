// Engineering notation with units in messages (cosim/core/units.hpp): SI prefixes for base units,
// powers of ten in threes otherwise, thousands grouped in counts; never "0.000000 s"; whole counts
// of steps.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cosim/core/units.hpp"

namespace cosim {
namespace {

TEST(Units, PrefixesForBaseUnits) {
  EXPECT_EQ(with_unit(8.7865747e-10, "s"), "878.7 ps");
  EXPECT_EQ(with_unit(1.25e-3, "m"), "1.250 mm");
  EXPECT_EQ(with_unit(10.34e-6, "m"), "10.34 um");
  EXPECT_EQ(with_unit(4.0167, "m/s"), "4.017 m/s");
  EXPECT_EQ(with_unit(30.0, "s"), "30.00 s");
  EXPECT_EQ(with_unit(5.81e6, "B", 3), "5.81 MB");
  EXPECT_EQ(with_unit(0.0, "s"), "0.000 s");
  EXPECT_EQ(with_unit(-2.5e-6, "m"), "-2.500 um");
}

TEST(Units, PowersOfTenForOtherUnitsAndRounding) {
  EXPECT_EQ(with_unit(1e8, "W/(m2 K)"), "100.0e6 W/(m2 K)");
  EXPECT_EQ(with_unit(300.0, "K"), "300.0 K");
  EXPECT_EQ(with_unit(1966.4, "K"), "1.966e3 K");
  EXPECT_EQ(with_unit(999.96, "m"), "1.000 km");  // rounded before the prefix is chosen
  EXPECT_EQ(with_unit(std::numeric_limits<double>::quiet_NaN(), "K"), "nan K");
  EXPECT_EQ(with_unit(-std::numeric_limits<double>::infinity(), "s"), "-inf s");
}

TEST(Units, CountsAreGroupedOrEngineering) {
  EXPECT_EQ(count_text(42), "42");
  EXPECT_EQ(count_text(3600), "3,600");
  EXPECT_EQ(count_text(182700), "182,700");
  EXPECT_EQ(count_text(2024640), "2,024,640");
  EXPECT_EQ(count_text(2.4e9), "2.400e9");
}

TEST(Units, WholeCountsWithinOnePartInABillion) {
  EXPECT_EQ(whole_count(100.0), 100);
  EXPECT_EQ(whole_count(1.0), 1);
  EXPECT_EQ(whole_count(2.5e-6 / 2.5e-8), 100);  // 99.999999999... by division
  EXPECT_EQ(whole_count(100.0 * (1 + 5e-10)), 100);
  EXPECT_EQ(whole_count(100.0 * (1 + 2e-9)), 0);
  EXPECT_EQ(whole_count(99.5), 0);
  EXPECT_EQ(whole_count(0.999999), 0);
  EXPECT_EQ(whole_count(0.0), 0);
  EXPECT_EQ(whole_count(-3.0), 0);
  EXPECT_EQ(whole_count(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(whole_count(std::numeric_limits<double>::infinity()), 0);
  EXPECT_EQ(whole_count(1e300), 0);
}

}  // namespace
}  // namespace cosim
