// Small helpers for the text formats: splitting and strict number parsing with locations.
#pragma once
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

}  // namespace ft::io
