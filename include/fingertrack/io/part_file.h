// A file written as <path>.part and given its name only once complete, so that a writer that
// fails half way leaves neither a half file nor a replaced earlier one.
#pragma once
#include <filesystem>
#include <fstream>
#include <string>

#include "fingertrack/core/error.h"

namespace ft::io {

class PartFile {
 public:
  /// Creates <path>.part (mode: std::ios::out, with std::ios::binary where wanted); fails naming path.
  PartFile(std::string path, std::ios::openmode mode) : path_(std::move(path)), part_(path_ + ".part") {
    out_.open(part_, mode | std::ios::out | std::ios::trunc);
    if (!out_) fail_file(path_, "cannot create file (" + part_ + ")");
  }
  PartFile(const PartFile&) = delete;
  PartFile& operator=(const PartFile&) = delete;
  ~PartFile() {
    if (committed_) return;
    out_.close();
    std::error_code ec;
    std::filesystem::remove(part_, ec);
  }
  std::ofstream& out() { return out_; }
  const std::string& path() const { return path_; }
  /// Flushes, closes and renames the part file to the path.
  void commit() {
    out_.flush();
    if (!out_) fail_file(path_, "write failed");
    out_.close();
    if (!out_) fail_file(path_, "write failed (closing " + part_ + ")");
    std::error_code ec;
    std::filesystem::rename(part_, path_, ec);
    if (ec) fail_file(path_, "cannot rename " + part_ + " to it: " + ec.message());
    committed_ = true;
  }

 private:
  std::string path_, part_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace ft::io
