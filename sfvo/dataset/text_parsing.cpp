#include "sfvo/dataset/text_parsing.h"

#include "sfvo/core/error.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

namespace sfvo::dataset {

std::vector<NumberedLine> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw_input_error(path, "file not found or unreadable");
  std::vector<NumberedLine> lines;
  std::string text;
  long number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (trim(text).empty()) continue;
    lines.push_back({number, text});
  }
  return lines;
}

std::vector<std::string> split(const std::string& text, const std::string& separators) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = text.find_first_of(separators, start);
    const size_t stop = end == std::string::npos ? text.size() : end;
    if (stop > start) out.push_back(text.substr(start, stop - start));
    start = stop + 1;
  }
  return out;
}

std::string trim(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const size_t last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

double parse_double(const std::string& raw, const std::string& path, long line, const std::string& what) {
  const std::string text = trim(raw);
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value)) {
    throw_input_error(path, line, what, "'" + text + "'");
  }
  return value;
}

long long parse_int64(const std::string& raw, const std::string& path, long line, const std::string& what) {
  const std::string text = trim(raw);
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) throw_input_error(path, line, what, "'" + text + "'");
  return value;
}

}  // namespace sfvo::dataset
