#pragma once

#include <stdexcept>
#include <string>

namespace sfvo {

/// Bad input at a boundary (file, JSON, command line, checkpoint, image): the message names the
/// source and, where it has one, the line: "<path>:<line>: expected <what>, got <found>".
/// Programs map it to exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// Formats "<path>:<line>: <message>" (the line is left out when it is 0).
std::string located(const std::string& path, long line, const std::string& message);

/// Throws InputError("<path>:<line>: expected <expected>, got <got>").
[[noreturn]] void throw_input_error(const std::string& path, long line, const std::string& expected,
                                    const std::string& got);

/// Throws InputError("<path>: <message>").
[[noreturn]] void throw_input_error(const std::string& path, const std::string& message);

}  // namespace sfvo
