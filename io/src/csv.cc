#include "fpr/io/csv.h"

#include "fpr/common/files.h"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <exception>
#include <stdexcept>

#include "fpr/common/config.h"

namespace fpr::io {

namespace {

// A stream's failure, with the system's reason when it left one.

std::vector<std::string> SplitLine(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string f = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    // Tolerate spaces around fields and a Windows line end.
    const auto first = f.find_first_not_of(" \t\r");
    const auto last = f.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? std::string() : f.substr(first, last - first + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

CsvTable CsvTable::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open CSV file");
  CsvTable t;
  t.path_ = path;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines
    std::vector<std::string> fields = SplitLine(line);
    if (t.header_.empty()) {
      // Readers go by name: a second column of the same name would be
      // silently ignored (the first wins), whichever the writer meant.
      for (std::size_t i = 0; i < fields.size(); ++i) {
        for (std::size_t k = 0; k < i; ++k) {
          if (fields[k] == fields[i]) {
            throw ConfigError(path + ":" + std::to_string(number) + ": column '" + fields[i] +
                              "' appears twice in the header (columns " + std::to_string(k + 1) + " and " +
                              std::to_string(i + 1) + ")");
          }
        }
      }
      t.header_ = std::move(fields);
      continue;
    }
    if (fields.size() != t.header_.size()) {
      throw ConfigError(path + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) +
                        " fields where the header has " + std::to_string(t.header_.size()));
    }
    t.rows_.push_back(std::move(fields));
    t.lines_.push_back(number);
  }
  if (t.header_.empty()) throw ConfigError(path + ": empty CSV file (expected a header row)");
  return t;
}

bool CsvTable::HasColumn(const std::string& name) const {
  for (const std::string& h : header_) {
    if (h == name) return true;
  }
  return false;
}

std::size_t CsvTable::Column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return i;
  }
  std::string list;
  for (const std::string& h : header_) list += (list.empty() ? "" : ", ") + h;
  throw ConfigError(path_ + ": no column '" + name + "' (columns: " + list + ")");
}

double CsvTable::Double(std::size_t row, std::size_t column) const {
  const std::string& s = rows_[row][column];
  const std::optional<double> v = ParseNumber(s, /*allow_non_finite=*/true);
  if (!v) {
    throw ConfigError(path_ + ":" + std::to_string(lines_[row]) + ": column '" + header_[column] + "': '" + s +
                      "' is not a number");
  }
  return *v;
}

std::int64_t CsvTable::Int64(std::size_t row, std::size_t column) const {
  const std::string& s = rows_[row][column];
  const std::optional<long long> v = ParseInteger(s);
  if (!v) {
    throw ConfigError(path_ + ":" + std::to_string(lines_[row]) + ": column '" + header_[column] + "': '" + s +
                      "' is not a 64-bit integer");
  }
  return static_cast<std::int64_t>(*v);
}

namespace {
// A CSV replaces only regular files, as every writer (fpr/common/files.h).
std::string PartialOf(const std::string& path) {
  CheckReplaceable(path);
  CheckReplaceable(path + ".partial");
  return path + ".partial";
}
}  // namespace

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header)
    : path_(path),
      columns_(header.size()),
      out_(PartialOf(path), std::ios::binary | std::ios::trunc),
      exceptions_(std::uncaught_exceptions()) {
  if (!out_) throw ConfigError(path + ": cannot write CSV file");
  Row(header);
}

CsvWriter::~CsvWriter() {
  if (closed_ || path_.empty() || !out_.is_open()) return;
  if (std::uncaught_exceptions() > exceptions_) return;  // a failed run: left as .partial
  try {
    Close();
  } catch (const ConfigError&) {
    // Left as .partial; a caller that must know calls Close itself.
  }
}

void CsvWriter::Close() {
  if (closed_) return;
  out_.flush();
  out_.close();
  if (!out_) throw ConfigError(path_ + ": cannot write (" + WriteFailureReason(path_) + ")");
  if (std::rename((path_ + ".partial").c_str(), path_.c_str()) != 0) {
    throw ConfigError(path_ + ": cannot write (" + std::strerror(errno) + ")");
  }
  closed_ = true;
}

void CsvWriter::Row(const std::vector<std::string>& fields) {
  if (fields.size() != columns_) {
    throw std::invalid_argument(path_ + ": row of " + std::to_string(fields.size()) + " fields, header has " +
                                std::to_string(columns_));
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].find_first_of(",\n\r") != std::string::npos) {
      throw std::invalid_argument(path_ + ": field '" + fields[i] + "' holds a comma or line break");
    }
    out_ << (i ? "," : "") << fields[i];
  }
  out_ << '\n';
  if (!out_) throw ConfigError(path_ + ": cannot write (" + WriteFailureReason(path_) + ")");
}

std::string CsvWriter::Num(double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, end);
}

}  // namespace fpr::io
