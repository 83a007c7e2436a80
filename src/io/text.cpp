#include "text.h"

#include <charconv>
#include <fstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/input.h"

namespace ft::io {

std::vector<std::string> split(std::string_view line, char sep, bool quotes) {
  std::vector<std::string> out;
  std::string cur;
  bool in_q = false;
  for (char c : line) {
    if (quotes && c == '"') {
      in_q = !in_q;
    } else if (c == sep && !in_q) {
      out.push_back(std::move(cur));
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(std::move(cur));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t' || s.back() == '\n')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

void append_fixed(std::string& out, double v, int decimals) {
  char b[400];  // DBL_MAX has 309 digits before the point
  const auto r = std::to_chars(b, b + sizeof b, v, std::chars_format::fixed, decimals);
  if (r.ec == std::errc()) out.append(b, r.ptr);
}

std::string fixed(double v, int decimals) {
  std::string s;
  append_fixed(s, v, decimals);
  return s;
}

bool parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::vector<std::string> read_lines(const std::string& path) {
  LineReader in(path, kMaxTextTakeBytes, "a text take");
  std::vector<std::string> lines;
  for (std::string l; in.next(l);) lines.push_back(std::move(l));
  return lines;
}

LineReader::LineReader(const std::string& path, uint64_t max_bytes, const std::string& what) {
  size_ = check_input_file(path, max_bytes, what);
  in_.open(path, std::ios::binary);
  if (!in_) fail_file(path, "cannot open file");
}

bool LineReader::next(std::string& line) {
  if (!std::getline(in_, line)) return false;
  bytes_ += line.size() + 1;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  ++line_;
  return true;
}

}  // namespace ft::io
