// Errors that name the file and the place in it.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace ft {

/// A malformed, truncated or unsupported input: what() reads "FILE: PLACE: WHAT".
class FormatError : public std::runtime_error {
 public:
  FormatError(std::string file, std::string place, std::string what);
  const std::string& file() const { return file_; }
  const std::string& place() const { return place_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_, place_, detail_;
};

/// Throws a FormatError located at a text line.
[[noreturn]] void fail_at_line(const std::string& file, size_t line, const std::string& what);
/// Throws a FormatError located at a byte offset.
[[noreturn]] void fail_at_byte(const std::string& file, uint64_t byte, const std::string& what);
/// Throws a FormatError about the file as a whole.
[[noreturn]] void fail_file(const std::string& file, const std::string& what);

}  // namespace ft
