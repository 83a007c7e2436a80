#include "fingertrack/core/input.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fingertrack/core/error.h"

namespace ft {

namespace {
std::string bytes_text(uint64_t n) {
  char buf[64];
  if (n >= (1ull << 30)) std::snprintf(buf, sizeof buf, "%.1f GiB", static_cast<double>(n) / (1ull << 30));
  else if (n >= (1ull << 20)) std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(n) / (1ull << 20));
  else std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(n));
  return buf;
}
}  // namespace

uint64_t check_input_file(const std::string& path, uint64_t max_bytes, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows symbolic links
  if (ec || st.type() == fs::file_type::not_found) fail_file(path, "cannot open " + what + ": " + (ec ? ec.message() : "no such file"));
  switch (st.type()) {
    case fs::file_type::regular: break;
    case fs::file_type::directory: fail_file(path, "is a directory, not " + what);
    case fs::file_type::fifo: fail_file(path, "is a FIFO (named pipe), not a regular file: " + what + " must be a file on disk");
    case fs::file_type::character:
    case fs::file_type::block: fail_file(path, "is a device, not a regular file: " + what + " must be a file on disk");
    case fs::file_type::socket: fail_file(path, "is a socket, not a regular file");
    default: fail_file(path, "is not a regular file");
  }
  const uint64_t size = fs::file_size(path, ec);
  if (ec) fail_file(path, "cannot read the size of " + what + ": " + ec.message());
  if (size > max_bytes)
    fail_file(path, "is " + bytes_text(size) + ", more than the " + bytes_text(max_bytes) + " that " + what + " may have");
  return size;
}

std::string read_input_file(const std::string& path, uint64_t max_bytes, const std::string& what) {
  const uint64_t size = check_input_file(path, max_bytes, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_file(path, "cannot open " + what);
  std::string s(size, '\0');
  in.read(s.data(), static_cast<std::streamsize>(size));
  // The file may have changed between stat and read: keep what was read, never more than asked.
  s.resize(static_cast<size_t>(in.gcount()));
  if (in.bad()) fail_file(path, "read failed");
  return s;
}

}  // namespace ft
