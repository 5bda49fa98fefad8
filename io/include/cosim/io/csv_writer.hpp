// A CSV file whose every column header names its unit ("time [s]"), written row by row.
//
//   cosim::io::CsvWriter probes(out / "probes.csv", {{"time", "s"}, {"T_rake_50um", "K"}});
//   probes.write_row({t, temperature});
//
// Dimensionless columns take the unit "1". Numbers are written with 17 significant digits, so a
// double read back is the double written.
#pragma once

#include <cstdio>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace cosim::io {

// One column: its name (no comma, bracket, quote or newline) and its SI unit ("K", "W/m", "1").
struct Column {
  std::string name;
  std::string unit;
};

// The header text "name [unit]" of a column (checks the name and unit; InternalError if bad).
std::string column_header(const Column& column);

class CsvWriter {
 public:
  // Creates (truncates) the file and writes the header line. Throws cosim::InputError when the
  // file cannot be opened (naming it), cosim::InternalError for a bad column name or unit.
  CsvWriter(const std::string& path, std::vector<Column> columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  CsvWriter(CsvWriter&& other) noexcept;
  CsvWriter& operator=(CsvWriter&& other) noexcept;

  // Writes one row; values.size() must equal the column count (InternalError otherwise).
  void write_row(std::span<const double> values);
  void write_row(std::initializer_list<double> values) {
    write_row(std::span<const double>(values.begin(), values.size()));
  }
  // Pushes buffered rows to the file (a run that dies keeps what was flushed).
  void flush();

  const std::vector<Column>& columns() const noexcept { return columns_; }
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
  std::vector<Column> columns_;
  std::FILE* file_ = nullptr;
};

}  // namespace cosim::io
