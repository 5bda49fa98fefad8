// CSV files with the unit of every column in its header.
#include "cosim/io/csv_writer.hpp"

#include <utility>

#include "cosim/core/errors.hpp"

namespace cosim::io {

namespace {
bool has_forbidden(const std::string& text) {
  return text.find_first_of(",[]\"\n\r") != std::string::npos;
}
}  // namespace

std::string column_header(const Column& column) {
  if (column.name.empty() || has_forbidden(column.name))
    throw InternalError("CSV column name '" + column.name +
                        "' is empty or holds one of , [ ] \" or a newline");
  if (column.unit.empty() || has_forbidden(column.unit))
    throw InternalError("CSV column '" + column.name + "' has no unit or a bad one ('" +
                        column.unit + "'); dimensionless columns take the unit \"1\"");
  return column.name + " [" + column.unit + "]";
}

CsvWriter::CsvWriter(const std::string& path, std::vector<Column> columns)
    : path_(path), columns_(std::move(columns)) {
  if (columns_.empty()) throw InternalError("CSV file " + path + " given no columns");
  std::string header;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) header += ',';
    header += column_header(columns_[c]);
  }
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw InputError("cannot open " + path + " for writing");
  std::fprintf(file_, "%s\n", header.c_str());
}

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);
}

CsvWriter::CsvWriter(CsvWriter&& other) noexcept
    : path_(std::move(other.path_)),
      columns_(std::move(other.columns_)),
      file_(std::exchange(other.file_, nullptr)) {}

CsvWriter& CsvWriter::operator=(CsvWriter&& other) noexcept {
  if (this != &other) {
    if (file_) std::fclose(file_);
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    file_ = std::exchange(other.file_, nullptr);
  }
  return *this;
}

void CsvWriter::write_row(std::span<const double> values) {
  if (values.size() != columns_.size())
    throw InternalError("CSV row for " + path_ + " has " + std::to_string(values.size()) +
                        " values, the file has " + std::to_string(columns_.size()) + " columns");
  for (std::size_t c = 0; c < values.size(); ++c)
    std::fprintf(file_, c ? ",%.17g" : "%.17g", values[c]);
  std::fputc('\n', file_);
}

void CsvWriter::flush() {
  if (std::fflush(file_) != 0) throw InputError("cannot write " + path_);
}

}  // namespace cosim::io
