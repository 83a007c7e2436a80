// Small helpers for the text formats: splitting and strict number parsing with locations.
#pragma once
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace ft::io {

/// Splits a line on sep; with quotes=true, double-quoted cells may contain sep.
std::vector<std::string> split(std::string_view line, char sep, bool quotes = false);
/// Strips trailing '\r' and surrounding blanks.
std::string_view trim(std::string_view s);
/// Parses a whole cell as a number; false when it is not one.
bool parse_double(std::string_view s, double& out);
/// Appends v in fixed notation with the given decimals, whatever its magnitude (1e300 has 300
/// digits: a fixed-size buffer would truncate it or, worse, be read past).
void append_fixed(std::string& out, double v, int decimals);
/// v in fixed notation (as append_fixed).
std::string fixed(double v, int decimals);
/// Reads every line of a regular file of at most kMaxTextTakeBytes; throws FormatError when it
/// cannot be opened or is not such a file.
std::vector<std::string> read_lines(const std::string& path);

/// Reads a regular file line by line ('\r' of CRLF stripped), counting lines from 1: a take of
/// many gigabytes is never held whole.
class LineReader {
 public:
  /// Opens path after check_input_file(path, max_bytes, what); throws FormatError.
  LineReader(const std::string& path, uint64_t max_bytes, const std::string& what);
  /// The next line into line; false at the end of the file.
  bool next(std::string& line);
  /// Number of the line last read (0 before the first).
  size_t line_number() const { return line_; }
  /// Bytes read so far (the lines and their ends) and the file's size.
  uint64_t bytes_read() const { return bytes_; }
  uint64_t size() const { return size_; }

 private:
  std::ifstream in_;
  size_t line_ = 0;
  uint64_t bytes_ = 0, size_ = 0;
};

}  // namespace ft::io
