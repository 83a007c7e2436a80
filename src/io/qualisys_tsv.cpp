// Qualisys TSV export of 3D data: KEY<TAB>value header lines, MARKER_NAMES, an optional
// "Frame Time ..." column header, then rows of X Y Z per marker in millimetres.
#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/input.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/topology.h"
#include "text.h"

namespace ft {

Take read_qualisys_tsv(const std::string& path, const ReadProgress& progress) {
  // Line by line: a long take's TSV is gigabytes, and its rows go straight into the tracks.
  io::LineReader lines(path, kMaxStreamedTextTakeBytes, "a text take");
  Take t;
  t.source = path;
  t.format = "qualisys-tsv";
  std::vector<std::string> names;
  double rate = 0, declared_frames = -1;
  bool has_frame_col = false, have_row = false;  // have_row: `line` is the first data row, read with the header
  std::string line;
  while (lines.next(line)) {
    const size_t ln = lines.line_number();
    const auto cells = io::split(line, '\t');
    const std::string key(io::trim(cells[0]));
    double dummy;
    if (key.empty()) continue;
    if (iequals(key, "Frame")) {
      has_frame_col = true;
      break;
    }
    if (io::parse_double(key, dummy)) {  // first data row of a file without column header
      have_row = true;
      break;
    }
    if (key == "MARKER_NAMES") {
      for (size_t i = 1; i < cells.size(); ++i)
        if (!io::trim(cells[i]).empty()) names.emplace_back(io::trim(cells[i]));
    } else if (key == "FREQUENCY") {
      if (cells.size() < 2 || !io::parse_double(cells[1], rate) || !(rate > 0)) fail_at_line(path, ln, "FREQUENCY is not a positive number");
    } else if (key == "NO_OF_FRAMES") {
      if (cells.size() < 2 || !io::parse_double(cells[1], declared_frames)) fail_at_line(path, ln, "NO_OF_FRAMES is not a number");
    } else if (key == "DATA_INCLUDED") {
      if (cells.size() < 2 || !iequals(io::trim(cells[1]), "3D"))
        fail_at_line(path, ln, "DATA_INCLUDED is not 3D: only 3D marker exports are supported");
    } else if (key == "MARKER_NAMES" || key == "NO_OF_MARKERS" || key == "NO_OF_CAMERAS" || key == "NO_OF_ANALOG" ||
               key == "ANALOG_FREQUENCY" || key == "DESCRIPTION" || key == "TIME_STAMP" || key == "TRAJECTORY_TYPES" ||
               key == "EVENT" || key == "MARKER_IDS") {
      std::string v;
      for (size_t i = 1; i < cells.size(); ++i) v += (i > 1 ? "\t" : "") + cells[i];
      t.meta["qualisys." + key] = v;
    } else {
      fail_at_line(path, ln, "unexpected header line '" + key + "': not a Qualisys TSV 3D export");
    }
  }
  if (names.empty()) fail_file(path, "no MARKER_NAMES line: not a Qualisys TSV 3D export");
  if (!(rate > 0)) fail_file(path, "no FREQUENCY line");
  const size_t first_col = has_frame_col ? 2 : 0;
  t.rate = rate;
  for (const auto& n : names) t.markers.push_back({n, true, {}});
  size_t zeros = 0, nan_cells = 0;
  while (have_row || lines.next(line)) {
    have_row = false;
    const size_t ln = lines.line_number();
    if (io::trim(line).empty()) continue;
    if (progress && t.frames % 256 == 0) progress(lines.bytes_read(), lines.size());
    auto cells = io::split(line, '\t');
    while (cells.size() > first_col + 3 * names.size() && io::trim(cells.back()).empty()) cells.pop_back();
    if (cells.size() < first_col + 3 * names.size())
      fail_at_line(path, ln, "row has " + std::to_string(cells.size()) + " cells, expected " +
                                 std::to_string(first_col + 3 * names.size()) + " (row truncated?)");
    if (cells.size() > first_col + 3 * names.size())
      fail_at_line(path, ln, "row has more cells (" + std::to_string(cells.size()) + ") than the markers named");
    if (t.frames == 0) {
      double tm;
      if (has_frame_col && io::parse_double(cells[1], tm)) t.start_time = tm;
      // Room for the frames NO_OF_FRAMES declares, so that the tracks neither regrow nor are
      // copied at the end (0.4 s of an hour's 3.9 s); never more than twice the rows the file
      // can hold at this row's length, whatever the header says.
      if (declared_frames > 0) {
        const double rows = 2.0 * static_cast<double>(lines.size()) / static_cast<double>(line.size() + 1) + 1;
        const auto room = static_cast<size_t>(std::min(declared_frames, rows));
        for (auto& m : t.markers) m.p.reserve(room);
      }
    }
    for (size_t m = 0; m < names.size(); ++m) {
      Vec3 p = Vec3::Zero();
      int present = 0;
      for (int a = 0; a < 3; ++a) {
        const auto& c = cells[first_col + 3 * m + a];
        // Empty, "null" and "nan" cells are how QTM versions write a marker not seen.
        if (io::trim(c).empty() || iequals(io::trim(c), "null") || iequals(io::trim(c), "nan")) {
          nan_cells++;
          continue;
        }
        ++present;
        if (!io::parse_double(c, p[a]) || !std::isfinite(p[a]))
          fail_at_line(path, ln, "marker '" + names[m] + "' " + "XYZ"[a] + ": '" + c + "' is not a number");
      }
      // QTM writes 0 0 0 for a marker it did not see.
      const bool all_zero = present == 3 && p.x() == 0 && p.y() == 0 && p.z() == 0;
      const bool missing = present < 3 || all_zero;
      zeros += all_zero;
      t.markers[m].p.push_back(missing ? nan_vec() : Vec3(p * 0.001));
    }
    ++t.frames;
  }
  for (auto& m : t.markers) m.p.shrink_to_fit();  // tracks seen for part of the take, or grown by doubling (no NO_OF_FRAMES)
  if (declared_frames >= 0 && static_cast<size_t>(declared_frames) != t.frames)
    fail_at_line(path, lines.line_number(), "file is truncated or padded: NO_OF_FRAMES says " +
                                                std::to_string(static_cast<size_t>(declared_frames)) + ", found " + std::to_string(t.frames));
  t.meta["units"] = "mm";
  if (zeros) t.meta["zero_points_read_as_missing"] = std::to_string(zeros);
  if (nan_cells) t.meta["empty_or_nan_cells_read_as_missing"] = std::to_string(nan_cells);
  return t;
}

}  // namespace ft
