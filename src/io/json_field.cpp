#include "fingertrack/io/json_field.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/input.h"

namespace ft {

namespace {
// nlohmann's messages start with "[json.exception.parse_error.101] "; the user needs the rest.
std::string without_prefix(const std::string& m) {
  std::string s = m;
  if (s.rfind("[json.exception.", 0) == 0)
    if (const auto e = s.find("] "); e != std::string::npos) s = s.substr(e + 2);
  // "parse error at line 3, column 7: syntax error ...": the place is given apart.
  if (s.rfind("parse error at line ", 0) == 0)
    if (const auto e = s.find(": "); e != std::string::npos) s = s.substr(e + 2);
  return s;
}
std::string line_col(const std::string& text, size_t byte) {
  byte = std::min(byte, text.size());
  size_t line = 1, col = 1;
  for (size_t i = 0; i < byte; ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}
std::string type_name(const nlohmann::json& j) { return j.type_name(); }
std::string shown(const nlohmann::json& j) {
  std::string s = json_dump(j);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}
}  // namespace

nlohmann::json read_json_file(const std::string& path, const std::string& what, std::initializer_list<const char*> skip) {
  const std::string text = read_input_file(path, kMaxJsonBytes, what);
  try {
    if (skip.size() == 0) return nlohmann::json::parse(text);
    // A key of the top-level object (depth 1) named in skip is discarded with its value.
    return nlohmann::json::parse(text, [&](int depth, nlohmann::json::parse_event_t ev, nlohmann::json& v) {
      if (ev != nlohmann::json::parse_event_t::key || depth != 1 || !v.is_string()) return true;
      const auto& k = v.get_ref<const std::string&>();
      return std::none_of(skip.begin(), skip.end(), [&](const char* s) { return k == s; });
    });
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts from 1 and points just past the offending character.
    throw FormatError(path, line_col(text, e.byte ? e.byte - 1 : 0), without_prefix(e.what()));
  } catch (const nlohmann::json::exception& e) {
    // A number too large for a double (1e999) is not a parse_error and has no position:
    // find the literal nlohmann quotes in the text.
    std::string place;
    const std::string m = without_prefix(e.what());
    if (const auto q = m.find('\''); q != std::string::npos)
      if (const auto q2 = m.find('\'', q + 1); q2 != std::string::npos)
        if (const auto at = text.find(m.substr(q + 1, q2 - q - 1)); at != std::string::npos) place = line_col(text, at);
    throw FormatError(path, place, m);
  }
}

std::string json_dump(const nlohmann::json& j, int indent) { return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace); }

JsonField::JsonField(const std::string& file, const nlohmann::json& j, std::string key) : file_(file), j_(j), key_(std::move(key)) {}

void JsonField::fail(const std::string& what) const { fail_file(file_, (key_.empty() ? std::string("document") : "key '" + key_ + "'") + ": " + what); }

bool JsonField::has(const char* key) const { return j_.is_object() && j_.contains(key); }

JsonField JsonField::operator[](const char* key) const {
  const std::string k = key_.empty() ? key : key_ + "." + key;
  if (!j_.is_object()) fail("expected an object, found " + type_name(j_));
  const auto it = j_.find(key);
  if (it == j_.end()) fail_file(file_, "key '" + k + "' is missing");
  return JsonField(file_, *it, k);
}

JsonField JsonField::operator[](size_t i) const {
  if (!j_.is_array()) fail("expected an array, found " + type_name(j_));
  if (i >= j_.size()) fail("has " + std::to_string(j_.size()) + " elements, element " + std::to_string(i) + " is missing");
  return JsonField(file_, j_[i], key_ + "[" + std::to_string(i) + "]");
}

size_t JsonField::size() const {
  if (!j_.is_array()) fail("expected an array, found " + type_name(j_));
  return j_.size();
}

double JsonField::number(double lo, double hi) const {
  if (!j_.is_number()) fail("expected a number, found " + type_name(j_) + " " + shown(j_));
  const double v = j_.get<double>();
  if (!std::isfinite(v)) fail(shown(j_) + " is not a finite number");
  if (v < lo || v > hi) fail(shown(j_) + " is outside [" + json_dump(lo) + ", " + json_dump(hi) + "]");
  return v;
}

int64_t JsonField::integer(int64_t lo, int64_t hi) const {
  if (!j_.is_number_integer()) fail("expected an integer, found " + type_name(j_) + " " + shown(j_));
  if (j_.is_number_unsigned() && j_.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) fail(shown(j_) + " is too large");
  const int64_t v = j_.get<int64_t>();
  if (v < lo || v > hi) fail(shown(j_) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

bool JsonField::boolean() const {
  if (!j_.is_boolean()) fail("expected true or false, found " + type_name(j_) + " " + shown(j_));
  return j_.get<bool>();
}

std::string JsonField::string() const {
  if (!j_.is_string()) fail("expected a string, found " + type_name(j_) + " " + shown(j_));
  return j_.get<std::string>();
}

std::string JsonField::one_of(std::initializer_list<const char*> choices) const {
  const std::string s = string();
  std::string list;
  for (const char* c : choices) {
    if (s == c) return s;
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  fail("'" + s + "' is not one of " + list);
}

std::vector<float> JsonField::floats(size_t n, double max_abs) const {
  const size_t k = size();
  if (n != npos && k != n) fail("has " + std::to_string(k) + " numbers, expected " + std::to_string(n));
  std::vector<float> out(k);
  for (size_t i = 0; i < k; ++i) {
    const auto& x = j_[i];
    if (!x.is_number()) (*this)[i].fail("expected a number, found " + type_name(x));
    const double v = x.get<double>();
    // A finite double beyond float's range would become infinite in the network.
    if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max()) (*this)[i].fail(shown(x) + " is not a finite 32-bit number");
    if (std::abs(v) > max_abs) (*this)[i].fail(shown(x) + " exceeds " + json_dump(max_abs) + " in magnitude (a corrupt file?)");
    out[i] = static_cast<float>(v);
  }
  return out;
}

std::vector<double> JsonField::numbers(size_t n, double lo, double hi) const {
  const size_t k = size();
  if (k != n) fail("has " + std::to_string(k) + " elements, expected " + std::to_string(n));
  std::vector<double> out(k);
  for (size_t i = 0; i < k; ++i) out[i] = (*this)[i].number(lo, hi);
  return out;
}

}  // namespace ft
