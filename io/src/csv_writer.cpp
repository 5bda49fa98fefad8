// CSV files with the unit of every column in its header.
#include "cosim/io/csv_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <utility>

#include "cosim/core/errors.hpp"
#include "cosim/io/atomic_file.hpp"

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
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) pending_ += ',';
    pending_ += column_header(columns_[c]);
  }
  pending_ += '\n';
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError("cannot open " + write_failure(path, errno) + " for writing");
  try {
    flush();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    ::unlink(path.c_str());  // absent rather than empty
    throw;
  }
}

CsvWriter::~CsvWriter() {
  if (fd_ < 0) return;
  try {
    flush();
  } catch (...) {  // cut back to whole lines already; the run reports its own failure
  }
  ::close(fd_);
}

CsvWriter::CsvWriter(CsvWriter&& other) noexcept
    : path_(std::move(other.path_)),
      columns_(std::move(other.columns_)),
      fd_(std::exchange(other.fd_, -1)),
      pending_(std::move(other.pending_)),
      written_(other.written_) {}

CsvWriter& CsvWriter::operator=(CsvWriter&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    fd_ = std::exchange(other.fd_, -1);
    pending_ = std::move(other.pending_);
    written_ = other.written_;
  }
  return *this;
}

void CsvWriter::write_row(std::span<const double> values) {
  if (values.size() != columns_.size())
    throw InternalError("CSV row for " + path_ + " has " + std::to_string(values.size()) +
                        " values, the file has " + std::to_string(columns_.size()) + " columns");
  char number[32];
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) pending_ += ',';
    pending_.append(number, std::size_t(std::snprintf(number, sizeof number, "%.17g", values[c])));
  }
  pending_ += '\n';
  if (pending_.size() > (std::size_t(1) << 20) || fd_ < 0) flush();
}

void CsvWriter::flush() {
  if (fd_ < 0) {  // failed before (and said so) or moved from: nothing more reaches the file
    pending_.clear();
    return;
  }
  std::size_t done = 0;
  while (done < pending_.size()) {
    const ssize_t n = ::write(fd_, pending_.data() + done, pending_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      // Whole lines only: what part of the rows reached the file goes again.
      [[maybe_unused]] const int cut = ::ftruncate(fd_, off_t(written_));
      ::lseek(fd_, off_t(written_), SEEK_SET);
      pending_.clear();
      ::close(fd_);
      fd_ = -1;
      throw InputError("cannot write " + write_failure(path_, error));
    }
    done += std::size_t(n);
  }
  written_ += pending_.size();
  pending_.clear();
}

}  // namespace cosim::io
