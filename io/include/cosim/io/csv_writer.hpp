// A CSV file whose every column header names its unit ("time [s]"), written row by row.
//
//   cosim::io::CsvWriter probes(out / "probes.csv", {{"time", "s"}, {"T_rake_50um", "K"}});
//   probes.write_row({t, temperature});
//
// Dimensionless columns take the unit "1". Numbers are written with 17 significant digits, so a
// double read back is the double written. The file holds whole lines only: rows are kept until
// flush() writes them, and a write that fails (a full disk) is cut back to the last whole line;
// a file whose header cannot be written is removed, never left empty.
#pragma once

#include <cstddef>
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
  // file cannot be opened or written (naming it and why; the file removed),
  // cosim::InternalError for a bad column name or unit.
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
  // Writes the rows kept so far (a run that dies keeps what was flushed). InputError "cannot
  // write PATH: reason" when the write fails, the file cut back to its last whole line; after
  // that the file takes no more rows (later calls do nothing).
  void flush();

  const std::vector<Column>& columns() const noexcept { return columns_; }
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
  std::vector<Column> columns_;
  int fd_ = -1;
  std::string pending_;      // rows not yet written
  std::size_t written_ = 0;  // bytes of whole lines in the file
};

}  // namespace cosim::io
