// Checks on files a user hands us, before a reader opens them: only regular files, and only
// as large as the format may sensibly be, so that a FIFO, a device such as /dev/zero or a
// directory gives a clear error instead of a read without bound.
#pragma once
#include <cstdint>
#include <string>

namespace ft {

/// Largest text take read whole (Qualisys TSV, BVH): those readers hold the lines in memory.
inline constexpr uint64_t kMaxTextTakeBytes = 4ull << 30;
/// Largest text take read line by line (Motive CSV): memory follows the markers seen, not the
/// file's size, so only the binary takes' bound applies.
inline constexpr uint64_t kMaxStreamedTextTakeBytes = 1ull << 40;
/// Largest JSON document read (model bundle, calibration, ground truth, training config).
inline constexpr uint64_t kMaxJsonBytes = 512ull << 20;
/// Largest binary take (C3D) read: the format's own counts bound it further.
inline constexpr uint64_t kMaxBinaryTakeBytes = 1ull << 40;

/// Returns the size of path after checking that it names a regular file (symbolic links
/// followed) of at most max_bytes; throws FormatError naming the file and what it is
/// otherwise (missing, a directory, a FIFO, a device, a socket, too large). what names the
/// content in the message, e.g. "a take" or "a model bundle".
uint64_t check_input_file(const std::string& path, uint64_t max_bytes, const std::string& what);

/// The whole file as bytes, after check_input_file.
std::string read_input_file(const std::string& path, uint64_t max_bytes, const std::string& what);

}  // namespace ft
