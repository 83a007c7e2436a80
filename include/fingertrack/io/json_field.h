// JSON files a user hands us (model bundle, calibration, ground truth, training config), read
// as untrusted input: every error names the file and the line or the key, e.g.
// "models/x/model.json: key 'pose.layers[1].b[3]': 1e+39 is not a finite 32-bit number".
#pragma once
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ft {

/// Reads and parses a JSON document (a regular file of at most kMaxJsonBytes); throws
/// FormatError naming the file and the line and column of a syntax error or an out-of-range number.
/// skip: top-level keys whose values are not kept (parsed and checked, never built: a 10-minute
/// take's ground truth holds 144,000 rows of joint angles that scoring does not need).
nlohmann::json read_json_file(const std::string& path, const std::string& what, std::initializer_list<const char*> skip = {});

/// dump() that never throws on strings that are not UTF-8 (they come from files and the
/// network): invalid bytes become U+FFFD.
std::string json_dump(const nlohmann::json& j, int indent = -1);

/// A value inside a JSON document with its key path, for checks whose errors name both the
/// file and the key. Read-only; the document must outlive it.
class JsonField {
 public:
  JsonField(const std::string& file, const nlohmann::json& j, std::string key = "");
  bool has(const char* key) const;
  /// The member key of an object (error when this is not an object or the key is missing).
  JsonField operator[](const char* key) const;
  /// Element i of an array (error when this is not an array or i is out of range).
  JsonField operator[](size_t i) const;
  /// Elements of an array (error when this is not one).
  size_t size() const;
  /// A finite number within [lo, hi].
  double number(double lo = -1e300, double hi = 1e300) const;
  /// An integer within [lo, hi].
  int64_t integer(int64_t lo, int64_t hi) const;
  bool boolean() const;
  std::string string() const;
  /// A string that is one of the choices.
  std::string one_of(std::initializer_list<const char*> choices) const;
  /// An array of finite numbers that fit a 32-bit float, each within [-max_abs, max_abs];
  /// n: the required length (npos: any).
  std::vector<float> floats(size_t n, double max_abs) const;
  /// An array of exactly n finite numbers within [lo, hi].
  std::vector<double> numbers(size_t n, double lo, double hi) const;
  const nlohmann::json& json() const { return j_; }
  const std::string& key() const { return key_; }
  [[noreturn]] void fail(const std::string& what) const;

  static constexpr size_t npos = static_cast<size_t>(-1);

 private:
  const std::string& file_;
  const nlohmann::json& j_;
  std::string key_;
};

}  // namespace ft
