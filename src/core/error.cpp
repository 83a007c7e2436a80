#include "fingertrack/core/error.h"

namespace ft {

FormatError::FormatError(std::string file, std::string place, std::string what)
    : std::runtime_error(file + ": " + (place.empty() ? "" : place + ": ") + what),
      file_(std::move(file)),
      place_(std::move(place)),
      detail_(std::move(what)) {}

void fail_at_line(const std::string& file, size_t line, const std::string& what) {
  throw FormatError(file, "line " + std::to_string(line), what);
}
void fail_at_byte(const std::string& file, uint64_t byte, const std::string& what) {
  throw FormatError(file, "byte " + std::to_string(byte), what);
}
void fail_file(const std::string& file, const std::string& what) { throw FormatError(file, "", what); }

}  // namespace ft
