// Helpers shared by the tests.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft::test {

/// A fresh directory under the system temp dir, one per test.
inline std::string temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto d = std::filesystem::temp_directory_path() / "fingertrack-tests" /
           (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

inline std::string fixture(const std::string& rel) { return std::string(FT_FIXTURES) + "/" + rel; }
inline bool have_fixture(const std::string& rel) { return std::filesystem::exists(fixture(rel)); }

#define FT_REQUIRE_FIXTURE(rel) \
  if (!::ft::test::have_fixture(rel)) GTEST_SKIP() << "fixture " << rel << " not present beside the checkout"

inline std::vector<char> read_bytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
inline void write_bytes(const std::string& p, const std::vector<char>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}
inline std::string read_text(const std::string& p) {
  auto b = read_bytes(p);
  return {b.begin(), b.end()};
}
inline void write_text(const std::string& p, const std::string& s) { write_bytes(p, {s.begin(), s.end()}); }

/// Expects both takes to hold the same markers (names, occlusions, positions within tol).
inline void expect_same_markers(const Take& a, const Take& b, double tol) {
  ASSERT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (size_t i = 0; i < a.markers.size(); ++i) {
    const auto& ma = a.markers[i];
    const auto& mb = b.markers[i];
    EXPECT_EQ(ma.name, mb.name);
    EXPECT_EQ(ma.labelled, mb.labelled) << ma.name;
    for (size_t f = 0; f < a.frames; ++f) {
      ASSERT_EQ(finite(ma.p[f]), finite(mb.p[f])) << ma.name << " frame " << f;
      if (finite(ma.p[f])) {
        ASSERT_LT((ma.p[f] - mb.p[f]).norm(), tol) << ma.name << " frame " << f;
      }
    }
  }
}

/// Expects an exception whose message contains every fragment.
template <class F>
void expect_error(F&& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    for (const auto& s : fragments) EXPECT_NE(what.find(s), std::string::npos) << "message: " << what << "\nlacks: " << s;
  }
}

}  // namespace ft::test
