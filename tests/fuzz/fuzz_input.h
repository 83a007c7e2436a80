// The fuzz input as a file: the readers take paths (they check the file's type and size and
// read it in chunks), so each input is written to an in-memory file and read from there.
#pragma once
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace ft::fuzz {

/// An anonymous in-memory file (memfd), reachable by path as /proc/self/fd/N.
class MemFile {
 public:
  MemFile() : fd_(memfd_create("fingertrack-fuzz", 0)), path_("/proc/self/fd/" + std::to_string(fd_)) {
    if (fd_ < 0) std::abort();
  }
  ~MemFile() { close(fd_); }
  /// Replaces the content and returns the path.
  const std::string& write(const uint8_t* data, size_t size) {
    if (ftruncate(fd_, 0) != 0) std::abort();
    for (size_t at = 0; at < size;) {
      const ssize_t n = pwrite(fd_, data + at, size - at, static_cast<off_t>(at));
      if (n <= 0) std::abort();
      at += static_cast<size_t>(n);
    }
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  int fd_;
  std::string path_;
};

/// A directory of this process under /dev/shm (tmpfs) for readers that take a directory.
class MemDir {
 public:
  MemDir() : dir_("/dev/shm/fingertrack-fuzz-" + std::to_string(getpid())) { std::filesystem::create_directories(dir_); }
  ~MemDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  /// Writes name inside the directory and returns the directory.
  const std::string& write(const std::string& name, const uint8_t* data, size_t size) {
    std::ofstream(dir_ + "/" + name, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return dir_;
  }

 private:
  std::string dir_;
};

}  // namespace ft::fuzz
