// Tests of io/: the VTU and PVD files parse as XML with the right counts (checked by Python's
// own XML parser, an independent reader), CSV headers carry units, bad fields are refused, a
// write that fails leaves whole files or none.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/io/vtk_writer.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return cosim::fem::testing::scratch_dir("cosim_io_test") / name;
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

bool have_python() {
  return std::system("python3 -c 'import xml.etree.ElementTree' 2>/dev/null") == 0;
}

// Runs a Python check on `file`; returns its exit status (0: the assertions in it held).
int python_check(const std::string& script, const fs::path& file) {
  const fs::path script_file = scratch("check.py");
  std::ofstream(script_file) << script;
  const std::string command = "python3 " + script_file.string() + " " + file.string();
  return std::system(command.c_str());
}

}  // namespace

TEST(CsvWriter, HeaderCarriesUnitsAndRowsRoundTrip) {
  const fs::path file = scratch("probes.csv");
  {
    cosim::io::CsvWriter csv(file.string(), {{"time", "s"}, {"T_A", "K"}, {"ratio", "1"}});
    csv.write_row({0.1, 300.25, 1.0 / 3.0});
    csv.write_row({0.2, 301.0, 2.0});
  }
  std::istringstream lines(read_all(file));
  std::string header, row;
  std::getline(lines, header);
  EXPECT_EQ(header, "time [s],T_A [K],ratio [1]");
  std::getline(lines, row);
  // 17 significant digits: the double read back is the double written.
  const double third = std::stod(row.substr(row.rfind(',') + 1));
  EXPECT_EQ(third, 1.0 / 3.0);
}

TEST(CsvWriter, RefusesColumnsWithoutUnitAndRowsOfWrongLength) {
  EXPECT_THROW(cosim::io::CsvWriter(scratch("a.csv").string(), {{"time", ""}}),
               cosim::InternalError);
  EXPECT_THROW(cosim::io::CsvWriter(scratch("b.csv").string(), {{"t,x", "s"}}),
               cosim::InternalError);
  cosim::io::CsvWriter csv(scratch("c.csv").string(), {{"time", "s"}});
  EXPECT_THROW(csv.write_row({1.0, 2.0}), cosim::InternalError);
  EXPECT_THROW(cosim::io::CsvWriter("/nonexistent-dir/x.csv", {{"time", "s"}}), cosim::InputError);
}

TEST(SummaryJson, WritesParsableJsonWithHeader) {
  const fs::path file = scratch("summary.json");
  auto summary = cosim::io::summary_header("fem_solver", "unit", 0xabcdefULL);
  summary["steps"] = 12;
  cosim::io::write_json_file(file.string(), summary);
  const auto back = nlohmann::json::parse(read_all(file));
  EXPECT_EQ(back["program"], "fem_solver");
  EXPECT_EQ(back["scene_hash"], "0000000000abcdef");
  EXPECT_EQ(back["steps"], 12);
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(VtkWriter, TriangleMeshParsesWithRightCounts) {
  if (!have_python()) GTEST_SKIP() << "python3 with xml.etree not available";
  // Two triangles on the unit square, a scalar and a 2-vector field.
  const std::vector<double> x = {0, 1, 1, 0}, y = {0, 0, 1, 1};
  const std::vector<std::uint32_t> triangles = {0, 1, 2, 0, 2, 3};
  const std::vector<double> temperature = {300, 310, 320, 330};
  const std::vector<double> velocity = {1, 2, 3, 4, 5, 6, 7, 8};
  const fs::path file = scratch("mesh.vtu");
  cosim::io::write_triangle_mesh_vtu(
      file.string(), x, y, triangles,
      {{"temperature", "K", 1, temperature}, {"velocity", "m/s", 2, velocity}});
  const char* script = R"(
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
piece = root.find('UnstructuredGrid/Piece')
assert piece.get('NumberOfPoints') == '4' and piece.get('NumberOfCells') == '2'
arrays = {a.get('Name'): a for a in piece.iter('DataArray')}
t = [float(v) for v in arrays['temperature [K]'].text.split()]
assert t == [300, 310, 320, 330], t
v = [float(x) for x in arrays['velocity [m/s]'].text.split()]
assert arrays['velocity [m/s]'].get('NumberOfComponents') == '3' and len(v) == 12 and v[5] == 0
assert [int(c) for c in arrays['connectivity'].text.split()] == [0, 1, 2, 0, 2, 3]
assert [int(c) for c in arrays['offsets'].text.split()] == [3, 6]
assert [int(c) for c in arrays['types'].text.split()] == [5, 5]
assert len(arrays['Points [m]'].text.split()) == 12
)";
  EXPECT_EQ(python_check(script, file), 0);
}

TEST(VtkWriter, PointCloudAndSeriesParse) {
  if (!have_python()) GTEST_SKIP() << "python3 with xml.etree not available";
  const std::vector<double> x = {0, 1, 2}, y = {0, 0, 1}, strain = {0, 0.5, 1};
  const fs::path file = scratch("particles_0000.vtu");
  cosim::io::write_point_cloud_vtu(file.string(), x, y, {{"plastic_strain", "1", 1, strain}});
  EXPECT_EQ(python_check(R"(
import sys, xml.etree.ElementTree as ET
piece = ET.parse(sys.argv[1]).getroot().find('UnstructuredGrid/Piece')
assert piece.get('NumberOfPoints') == '3' and piece.get('NumberOfCells') == '3'
arrays = {a.get('Name'): a for a in piece.iter('DataArray')}
assert [int(c) for c in arrays['types'].text.split()] == [1, 1, 1]
assert [float(c) for c in arrays['plastic_strain [1]'].text.split()] == [0, 0.5, 1]
)",
                         file),
            0);
  const fs::path series = scratch("particles.pvd");
  cosim::io::PvdSeries pvd(series.string());
  pvd.add(0.0, "particles_0000.vtu");
  pvd.add(1e-6, "particles_0001.vtu");
  EXPECT_EQ(python_check(R"(
import sys, xml.etree.ElementTree as ET
sets = ET.parse(sys.argv[1]).getroot().findall('Collection/DataSet')
assert [s.get('file') for s in sets] == ['particles_0000.vtu', 'particles_0001.vtu']
assert float(sets[1].get('timestep')) == 1e-6
)",
                         series),
            0);
}

TEST(VtkWriter, RefusesInconsistentFields) {
  const std::vector<double> x = {0, 1}, y = {0, 0}, wrong = {1, 2, 3};
  EXPECT_THROW(cosim::io::write_point_cloud_vtu(scratch("bad.vtu").string(), x, y,
                                                {{"temperature", "K", 1, wrong}}),
               cosim::InternalError);
  const std::vector<std::uint32_t> bad_triangle = {0, 1, 5};
  EXPECT_THROW(
      cosim::io::write_triangle_mesh_vtu(scratch("bad2.vtu").string(), x, y, bad_triangle, {}),
      cosim::InternalError);
}

// Writes that fail (a full disk, here a file-size limit: EFBIG once SIGXFSZ is ignored) leave
// whole files or none: a CSV cut back to its last whole line, no .tmp, no empty file; the error
// names the file and the cause.
class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
  }
  void TearDown() override {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }
  void limit(rlim_t bytes) {
    rlimit now = saved_;
    now.rlim_cur = bytes;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &now), 0);
  }
  rlimit saved_{};
  void (*previous_)(int) = SIG_DFL;
};

std::string error_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const cosim::InputError& error) {
    return error.what();
  }
  return "(no InputError)";
}

TEST_F(FullDisk, CsvKeepsWholeLinesAndNamesTheFile) {
  const fs::path file = scratch("full.csv");
  limit(1000);
  cosim::io::CsvWriter csv(file.string(), {{"time", "s"}, {"temperature", "K"}});
  const std::string message = error_of([&] {
    for (int row = 0; row < 100; ++row) {
      csv.write_row({row * 1e-3, 300.0 + row / 3.0});
      csv.flush();
    }
  });
  EXPECT_EQ(message, "cannot write " + file.string() + ": File too large");
  csv.write_row({1.0, 2.0});  // after the failure: taken, never written
  csv.flush();
  const std::string text = read_all(file);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_LE(text.size(), 1000u);
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 1) << line;
}

TEST_F(FullDisk, CsvWhoseHeaderCannotBeWrittenIsAbsent) {
  const fs::path file = scratch("no_room.csv");
  limit(4);  // less than the header "time [s]\n"
  const std::string message = error_of([&] {
    cosim::io::CsvWriter csv(file.string(), {{"time", "s"}});
  });
  EXPECT_EQ(message, "cannot write " + file.string() + ": File too large");
  EXPECT_FALSE(fs::exists(file));
}

TEST_F(FullDisk, JsonIsWholeOrAbsentWithNoTemporaryLeft) {
  const fs::path file = scratch("summary_full.json");
  nlohmann::json big;
  big["text"] = std::string(100000, 'x');
  limit(4096);
  const std::string message = error_of([&] { cosim::io::write_json_file(file.string(), big); });
  EXPECT_EQ(message, "cannot write " + file.string() + ": File too large");
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  cosim::io::write_json_file(file.string(), {{"status", "failed"}});  // a small one fits
  EXPECT_EQ(nlohmann::json::parse(read_all(file))["status"], "failed");
}
