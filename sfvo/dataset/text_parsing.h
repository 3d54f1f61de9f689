#pragma once

#include <string>
#include <vector>

namespace sfvo::dataset {

/// A line of a text file with its 1-based number (for error messages).
struct NumberedLine {
  long number = 0;
  std::string text;
};

/// Reads a text file into lines (a trailing '\r' is dropped); blank lines are skipped.
/// Throws InputError naming the file when it cannot be opened.
std::vector<NumberedLine> read_lines(const std::string& path);

/// Splits on any of `separators`, dropping empty fields.
std::vector<std::string> split(const std::string& text, const std::string& separators);

/// Parses a finite double; throws InputError "path:line: expected <what>, got '<text>'".
double parse_double(const std::string& text, const std::string& path, long line, const std::string& what);

/// Parses a signed 64-bit integer; throws InputError naming path and line.
long long parse_int64(const std::string& text, const std::string& path, long line, const std::string& what);

/// Trims blanks on both sides.
std::string trim(const std::string& text);

}  // namespace sfvo::dataset
