// Recording formats: C3D, Motive CSV 1.21-1.23, Qualisys TSV, BVH.
#pragma once
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

/// Called as a take is read: bytes of the file done and in all (C3D, Motive CSV and Qualisys
/// TSV, which are read a block or a line at a time; BVH is parsed whole).
using ReadProgress = std::function<void(uint64_t done, uint64_t total)>;

struct ReadOptions {
  std::string rigid_body_name = "Hand";
  /// Markers to solve the rigid body from when the file stores no pose. Empty: the
  /// markers named "hand_*" (case-insensitive) when there are three or more.
  std::vector<std::string> rigid_body_markers;
  double bvh_unit_m = 0.01;  ///< BVH stores no unit; centimetres unless told
  ReadProgress progress;     ///< optional: where the read is
};

/// The extension of a path's file name, lower case, without the dot ("c3d"; "" when none).
std::string file_extension(const std::string& path);
/// Reads any supported file, chosen by extension (.c3d .csv .tsv .bvh) or content.
Take read_take(const std::string& path, const ReadOptions& opt = {});
/// The markers read_take solves a rigid body from when the file stores none: the "hand_*"
/// markers (not joints), when there are three or more; else none.
std::vector<std::string> default_rigid_body_markers(const Take& take);
/// Writes .c3d or .csv (Motive 1.23) by extension.
void write_take(const std::string& path, const Take& take);

Take read_c3d(const std::string& path, const ReadProgress& progress = {});

/// A C3D file read block of frames by block of frames: the header and the parameters when it is
/// opened, positions when asked for, so that a few points of a long take, or a whole take block
/// by block, are read in memory bounded by the block (read_c3d is built on it).
class C3dReader {
 public:
  /// Opens and checks the file (header, parameters, that it holds every frame it declares).
  explicit C3dReader(const std::string& path);
  ~C3dReader();
  C3dReader(C3dReader&&) noexcept;
  /// The take as the file describes it, without positions: its tracks are layout().frames
  /// long and none seen; rigid bodies carry their definitions, not yet their poses.
  const Take& layout() const noexcept;
  /// Positions of the points asked for in frames [f0, f0 + n): out[k * n + (f - f0)] for
  /// points[k], NaN where not seen. Throws FormatError naming the byte of a value that is not a
  /// number, std::out_of_range for frames or points the file does not have.
  void read(size_t f0, size_t n, std::span<const size_t> points, Vec3* out);
  /// Frames that one read from the disk holds (about 8 MB of them).
  size_t chunk_frames() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct C3dWriteOptions {
  bool big_endian = false;          ///< MIPS byte order (processor type 86) instead of Intel
  bool integer = false;             ///< 16-bit integer storage instead of float
  double integer_scale_mm = 0.1;    ///< mm per integer unit (0.1 mm covers +-3.2 m)
};
/// Writes points in mm (float, Intel order unless told), rigid bodies in a FINGERTRACK parameter group.
void write_c3d(const std::string& path, const Take& take);
void write_c3d(const std::string& path, const Take& take, const C3dWriteOptions& opt);

Take read_motive_csv(const std::string& path, const ReadProgress& progress = {});
void write_motive_csv(const std::string& path, const Take& take);

/// Positions of one point over a block of frames, for a take written as it goes: fills
/// out[0, n) with point's positions in frames [f0, f0 + n), NaN where not seen.
using PointBlock = std::function<void(size_t point, size_t f0, size_t n, Vec3* out)>;
/// A take's own positions, as a writer asks for them (the take must outlive the PointBlock).
PointBlock points_of(const Take& take);

/// Writes a take block of frames by block of frames, so that its positions need not all be
/// held at once. The file is written as <path>.part and takes its name only when close()
/// finds every frame written: a solve that fails half way leaves no half file, nor replaces
/// an earlier one.
class TakeWriter {
 public:
  virtual ~TakeWriter() = default;
  /// Writes the next n frames; points(i, f0, n, out) gives marker i's positions.
  virtual void write(size_t n, const PointBlock& points) = 0;
  /// Completes the file and gives it its name; throws unless every frame was written.
  virtual void close() = 0;
  /// Frames written so far.
  size_t written() const noexcept { return written_; }

 protected:
  size_t written_ = 0;
};

/// A writer for path (.c3d or .csv by extension) whose header comes from layout: the markers'
/// names and labelled flags, rate, frames, start time, meta and rigid bodies; layout's
/// positions are not read. layout must outlive the writer (a CSV reads the rigid bodies'
/// poses at the frames it writes).
std::unique_ptr<TakeWriter> open_take_writer(const std::string& path, const Take& layout);
std::unique_ptr<TakeWriter> open_c3d_writer(const std::string& path, const Take& layout, const C3dWriteOptions& opt = {});
std::unique_ptr<TakeWriter> open_motive_csv_writer(const std::string& path, const Take& layout);
/// Writes every frame of a take held whole through w (opened on that take) and closes it;
/// std::logic_error (and no file) when a track's length disagrees with the take's.
void write_all(TakeWriter& w, const Take& take);

Take read_qualisys_tsv(const std::string& path, const ReadProgress& progress = {});

}  // namespace ft
