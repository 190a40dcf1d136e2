// CSV files of the dataset formats (docs/formats.md): a header row, then
// comma-separated values; readers go by column name, so columns may come in
// any order and extra columns are ignored. No quoting: no field of ours holds a
// comma (the writer refuses one).
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace fpr::io {

class CsvTable {
 public:
  // Throws ConfigError naming the file (and line) when it is missing, has no
  // header, or a row has a different number of fields than the header.
  static CsvTable Load(const std::string& path);

  const std::string& path() const { return path_; }
  std::size_t Rows() const { return rows_.size(); }
  std::size_t Columns() const { return header_.size(); }
  bool HasColumn(const std::string& name) const;
  // Throws ConfigError "file: no column 'x' (columns: ...)".
  std::size_t Column(const std::string& name) const;
  const std::string& Cell(std::size_t row, std::size_t column) const { return rows_[row][column]; }
  const std::string& Header(std::size_t column) const { return header_[column]; }
  // Typed cells; throw ConfigError "file:line: column 'x': 'abc' is not ...".
  double Double(std::size_t row, std::size_t column) const;
  std::int64_t Int64(std::size_t row, std::size_t column) const;

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<int> lines_;  // file line of each row, for messages
};

// Writes `path` under the name `path.partial` while it grows, renamed to
// `path` by Close (io/output.h's rule): a run that stops early, by an
// exception or a signal, leaves a ".partial" file, never a cut-off one
// under the real name, and the previous `path` stays until the new one is
// complete.
class CsvWriter {
 public:
  // Creates (truncates) `path.partial` and writes the header. Throws
  // ConfigError when the file cannot be written.
  CsvWriter(const std::string& path, const std::vector<std::string>& header);
  CsvWriter(CsvWriter&&) = default;
  // Without Close: renamed if no exception is unwinding and every write
  // succeeded, else left as `path.partial`.
  ~CsvWriter();
  // Throws std::invalid_argument for a wrong field count or a field with a
  // comma or line break; ConfigError on a write error.
  void Row(const std::vector<std::string>& fields);
  // Flushes and renames to `path`. Throws ConfigError on a write error (the
  // file then stays `path.partial`).
  void Close();
  const std::string& path() const { return path_; }
  // Shortest text that reads back to the same double.
  static std::string Num(double value);

 private:
  std::string path_;
  std::size_t columns_;
  std::ofstream out_;
  int exceptions_ = 0;  // std::uncaught_exceptions() at construction
  bool closed_ = false;
};

}  // namespace fpr::io
