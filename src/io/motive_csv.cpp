// Motive CSV export, format versions 1.21-1.24: a metadata line, a blank line, header
// rows (type, name, ID, property, axis), then one row per frame; empty cells = no data.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/io/part_file.h"
#include "fingertrack/core/input.h"
#include "fingertrack/core/topology.h"
#include "text.h"

namespace ft {

namespace {

struct Column {
  std::string type, name, id, prop, axis;
};

bool starts_with_ci(std::string_view s, std::string_view p) { return s.size() >= p.size() && iequals(s.substr(0, p.size()), p); }

struct BodyCols {
  int qx = -1, qy = -1, qz = -1, qw = -1, px = -1, py = -1, pz = -1, err = -1;
  std::string id;
};
struct MarkerCols {
  int x = -1, y = -1, z = -1;
  std::string type;
};

}  // namespace

Take read_motive_csv(const std::string& path, const ReadProgress& progress) {
  // Line by line: a long take's CSV is gigabytes, and its rows go straight into the tracks.
  io::LineReader lines(path, kMaxStreamedTextTakeBytes, "a text take");
  std::string line;
  if (!lines.next(line)) fail_file(path, "file is empty");
  const auto meta_cells = io::split(line, ',');
  std::map<std::string, std::string> meta;
  for (size_t i = 0; i + 1 < meta_cells.size(); i += 2) meta[std::string(io::trim(meta_cells[i]))] = std::string(io::trim(meta_cells[i + 1]));
  if (!meta.count("Format Version")) fail_at_line(path, 1, "no 'Format Version' field: not a Motive CSV export");
  const std::string version = meta["Format Version"];
  double v = 0;
  if (!io::parse_double(version, v) || v < 1.2 || v >= 1.3)
    fail_at_line(path, 1, "Format Version " + version + " is not supported (expected 1.21 to 1.24)");

  Take t;
  t.source = path;
  t.format = "motive-csv " + version;
  for (const auto& [k, val] : meta) t.meta["motive." + k] = val;
  double rate = 0;
  if (meta.count("Export Frame Rate") && io::parse_double(meta["Export Frame Rate"], rate)) {
  } else if (meta.count("Capture Frame Rate") && io::parse_double(meta["Capture Frame Rate"], rate)) {
  } else {
    fail_at_line(path, 1, "no readable 'Export Frame Rate' or 'Capture Frame Rate'");
  }
  if (!(rate > 0)) fail_at_line(path, 1, "frame rate " + std::to_string(rate) + " is not positive");
  t.rate = rate;
  double to_m = 1.0;
  if (meta.count("Length Units")) {
    const auto& u = meta["Length Units"];
    if (iequals(u, "Meters")) to_m = 1.0;
    else if (iequals(u, "Millimeters")) to_m = 0.001;
    else if (iequals(u, "Centimeters")) to_m = 0.01;
    else fail_at_line(path, 1, "Length Units '" + u + "' is not one of Meters, Centimeters, Millimeters");
    t.meta["units"] = u;
  } else {
    t.meta["units"] = "not stated; Motive's default Meters assumed";
  }
  const std::string rot = meta.count("Rotation Type") ? meta["Rotation Type"] : "Quaternion";

  // Header rows: everything between the blank line and the "Frame" row.
  std::vector<std::vector<std::string>> head;
  size_t axis_line = 0;  // 0-based, as the line numbers below add 1
  while (lines.next(line)) {
    if (head.empty() && io::trim(line).empty()) continue;
    auto cells = io::split(line, ',', true);
    head.push_back(cells);
    if (!cells.empty() && iequals(io::trim(cells[0]), "Frame")) {
      axis_line = lines.line_number() - 1;
      break;
    }
  }
  if (axis_line == 0) fail_at_line(path, lines.line_number(), "no header row starting with 'Frame' found");
  if (head.size() < 4) fail_at_line(path, axis_line + 1, "expected type, name, ID and property rows above the 'Frame' row");
  const auto& types = head[0];
  const auto& names = head[1];
  const auto& ids = head.size() >= 5 ? head[2] : std::vector<std::string>{};
  const auto& props = head[head.size() - 2];
  const auto& axes = head.back();
  const size_t ncols = axes.size();
  std::vector<Column> cols(ncols);
  auto cell = [](const std::vector<std::string>& r, size_t i) { return i < r.size() ? std::string(io::trim(r[i])) : std::string(); };
  for (size_t c = 2; c < ncols; ++c) cols[c] = {cell(types, c), cell(names, c), cell(ids, c), cell(props, c), cell(axes, c)};

  std::vector<std::string> body_order, marker_order;
  std::map<std::string, BodyCols> bodies;
  std::map<std::string, MarkerCols> markers;  // includes rigid-body (expected) markers
  for (size_t c = 2; c < ncols; ++c) {
    const auto& col = cols[c];
    if (col.type.empty() && col.axis.empty()) continue;  // trailing comma
    const int ci = static_cast<int>(c);
    if (iequals(col.type, "Rigid Body") || iequals(col.type, "Bone")) {
      if (!bodies.count(col.name)) body_order.push_back(col.name);
      auto& b = bodies[col.name];
      b.id = col.id;
      if (iequals(col.prop, "Rotation")) {
        if (!iequals(rot, "Quaternion"))
          fail_at_line(path, 1, "Rotation Type '" + rot + "' is not supported: export rigid bodies as Quaternion");
        if (col.axis == "X") b.qx = ci;
        else if (col.axis == "Y") b.qy = ci;
        else if (col.axis == "Z") b.qz = ci;
        else if (col.axis == "W") b.qw = ci;
      } else if (iequals(col.prop, "Position")) {
        if (col.axis == "X") b.px = ci;
        else if (col.axis == "Y") b.py = ci;
        else if (col.axis == "Z") b.pz = ci;
      } else if (iequals(col.prop, "Mean Marker Error") || iequals(col.prop, "Error Per Marker")) {
        b.err = ci;
      } else {
        t.meta["ignored column " + std::to_string(c + 1)] = col.type + " " + col.name + " " + col.prop;
      }
    } else if (iequals(col.type, "Marker") || iequals(col.type, "Rigid Body Marker") || iequals(col.type, "Bone Marker")) {
      const std::string key = col.type + "|" + col.name;
      if (!markers.count(key)) marker_order.push_back(key);
      auto& m = markers[key];
      m.type = col.type;
      if (iequals(col.prop, "Position")) {
        if (col.axis == "X") m.x = ci;
        else if (col.axis == "Y") m.y = ci;
        else if (col.axis == "Z") m.z = ci;
      } else {
        t.meta["ignored column " + std::to_string(c + 1)] = col.type + " " + col.name + " " + col.prop;  // Marker Quality
      }
    } else {
      fail_at_line(path, 3, "column " + std::to_string(c + 1) + " has type '" + col.type +
                                "', which this reader does not know (Rigid Body, Rigid Body Marker, Marker, Bone, Bone Marker)");
    }
  }
  for (const auto& [n, b] : bodies)
    if (b.qx < 0 || b.qy < 0 || b.qz < 0 || b.qw < 0 || b.px < 0 || b.py < 0 || b.pz < 0)
      fail_at_line(path, axis_line + 1, "rigid body '" + n + "' lacks some of its rotation X Y Z W / position X Y Z columns");
  for (const auto& [k, m] : markers)
    if (m.x < 0 || m.y < 0 || m.z < 0) fail_at_line(path, axis_line + 1, "marker '" + k.substr(k.find('|') + 1) + "' lacks X, Y or Z");

  // The tracks, filled row by row.
  struct MarkerIn {
    MarkerCols c;
    size_t track;
  };
  struct BodyIn {
    BodyCols c;
    RigidBodyTrack b;
  };
  struct DefIn {  // an expected ("Rigid Body Marker") position, averaged in its body's frame
    MarkerCols c;
    size_t body;
    std::string name;
    Vec3 sum = Vec3::Zero();
    size_t n = 0;
  };
  std::vector<MarkerIn> mins;
  for (const auto& key : marker_order) {
    const auto& mc = markers.at(key);
    if (iequals(mc.type, "Rigid Body Marker") || iequals(mc.type, "Bone Marker")) continue;  // used for definitions below
    MarkerTrack m;
    m.name = key.substr(key.find('|') + 1);
    m.labelled = !starts_with_ci(m.name, "Unlabeled") && !starts_with_ci(m.name, "Unlabelled");
    mins.push_back({mc, t.markers.size()});
    t.markers.push_back(std::move(m));
  }
  std::vector<BodyIn> bins;
  std::vector<DefIn> defs;
  for (const auto& name : body_order) {
    BodyIn bi{bodies.at(name), {}};
    bi.b.name = name;
    bi.b.origin = "file";
    double idv = 0;
    if (io::parse_double(bi.c.id, idv)) bi.b.id = static_cast<int>(idv);
    for (const auto& key : marker_order) {
      const auto& mc = markers.at(key);
      const std::string mname = key.substr(key.find('|') + 1);
      if (!(iequals(mc.type, "Rigid Body Marker") || iequals(mc.type, "Bone Marker"))) continue;
      if (!starts_with_ci(mname, name + "_")) continue;
      defs.push_back({mc, bins.size(), mname});
    }
    bins.push_back(std::move(bi));
  }

  // Data rows.
  std::vector<double> r(ncols, kNaN);
  size_t frames = 0;
  double first_time = 0;
  while (lines.next(line)) {
    if (io::trim(line).empty()) continue;
    const size_t ln = lines.line_number();
    auto cells = io::split(line, ',');
    std::fill(r.begin(), r.end(), kNaN);
    double fr = 0;
    if (cells.empty() || !io::parse_double(cells[0], fr))
      fail_at_line(path, ln, "frame number '" + (cells.empty() ? std::string() : cells[0]) + "' is not a number");
    if (cells.size() > ncols + 1)
      fail_at_line(path, ln, "row has " + std::to_string(cells.size()) + " cells, the header " + std::to_string(ncols));
    for (size_t c = 1; c < std::min(cells.size(), ncols); ++c) {
      if (io::trim(cells[c]).empty()) continue;
      if (!io::parse_double(cells[c], r[c]) || !std::isfinite(r[c]))
        fail_at_line(path, ln, "column " + std::to_string(c + 1) + " ('" + cols[c].name + " " + cols[c].prop + " " +
                                   cols[c].axis + "'): '" + cells[c] + "' is not a number");
    }
    if (frames == 0) first_time = r.size() > 1 && std::isfinite(r[1]) ? r[1] : 0.0;
    const size_t f = frames++;
    if (progress && f % 256 == 0) progress(lines.bytes_read(), lines.size());
    for (auto& mi : mins) {  // a frame appended; not seen (any cell empty) stores nothing outside the span
      const Vec3 v(r[mi.c.x], r[mi.c.y], r[mi.c.z]);
      t.markers[mi.track].p.push_back(finite(v) ? Vec3(v * to_m) : nan_vec());
    }
    for (auto& bi : bins) {
      auto& b = bi.b;
      const auto& bc = bi.c;
      b.world_T_body.emplace_back();
      b.valid.push_back(0);
      b.mean_error.push_back(kNaN);
      const Eigen::Vector4d q(r[bc.qx], r[bc.qy], r[bc.qz], r[bc.qw]);
      const Vec3 p(r[bc.px], r[bc.py], r[bc.pz]);
      if (!q.allFinite() || !finite(p)) continue;
      if (std::abs(q.norm() - 1.0) > 1e-3)
        fail_at_line(path, ln, "rigid body '" + b.name + "' quaternion has norm " + std::to_string(q.norm()) + ", not 1");
      b.world_T_body[f] = {quat_from_xyzw(q[0], q[1], q[2], q[3]).normalized(), p * to_m};
      b.valid[f] = 1;
      if (bc.err >= 0 && std::isfinite(r[bc.err])) b.mean_error[f] = r[bc.err] * to_m;
    }
    for (auto& d : defs) {
      const auto& b = bins[d.body].b;
      const Vec3 p = Vec3(r[d.c.x], r[d.c.y], r[d.c.z]) * to_m;
      if (!b.valid[f] || !finite(p)) continue;
      d.sum += b.world_T_body[f].inverse() * p;
      ++d.n;
    }
  }
  if (meta.count("Total Exported Frames")) {
    double n = 0;
    if (io::parse_double(meta["Total Exported Frames"], n) && static_cast<size_t>(n) != frames)
      fail_at_line(path, lines.line_number(), "file is truncated or padded: the header says " + meta["Total Exported Frames"] +
                                                  " frames, the file holds " + std::to_string(frames));
  }
  t.frames = frames;
  t.start_time = first_time;
  for (auto& m : t.markers) m.p.shrink_to_fit();
  for (const auto& d : defs) {
    if (d.n == 0) continue;
    // Motive names the expected marker "<Body>_<k>" and the measured one "<Body>:Marker<k>".
    auto& b = bins[d.body].b;
    const std::string k = d.name.substr(b.name.size() + 1);
    const bool digits = !k.empty() && k.find_first_not_of("0123456789") == std::string::npos;
    b.definition.push_back({digits ? "Marker" + k : k, d.sum / static_cast<double>(d.n)});
  }
  for (auto& bi : bins) t.rigid_bodies.push_back(std::move(bi.b));
  return t;
}

namespace {

// Motive's CSV 1.23: the header from the layout, then a line per frame as the frames come.
class MotiveCsvWriter final : public TakeWriter {
 public:
  MotiveCsvWriter(const std::string& path, const Take& take) : file_(path, std::ios::out), take_(take) {
    std::ofstream& out = file_.out();
    const std::string take_name = take.meta.count("take_name") ? take.meta.at("take_name") : "fingertrack";
    const std::string buf = io::fixed(take.rate, 6);
    out << "Format Version,1.23,Take Name," << take_name << ",Take Notes,,Capture Frame Rate," << buf
        << ",Export Frame Rate," << buf << ",Capture Start Time,,Capture Start Frame,0,Total Frames in Take,"
        << take.frames << ",Total Exported Frames," << take.frames
        << ",Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global\n\n";
    std::vector<Column> cols;
    for (const auto& b : take.rigid_bodies) {
      const std::string id = std::to_string(b.id);
      for (const char* a : {"X", "Y", "Z", "W"}) cols.push_back({"Rigid Body", b.name, id, "Rotation", a});
      for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Rigid Body", b.name, id, "Position", a});
      cols.push_back({"Rigid Body", b.name, id, "Mean Marker Error", ""});
      for (const auto& d : b.definition) {
        std::string k = d.name;
        if (starts_with_ci(k, "Marker") && k.size() > 6 && k.find_first_not_of("0123456789", 6) == std::string::npos) k = k.substr(6);
        for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Rigid Body Marker", b.name + "_" + k, id, "Position", a});
        cols.push_back({"Rigid Body Marker", b.name + "_" + k, id, "Marker Quality", ""});
      }
    }
    for (size_t i = 0; i < take.markers.size(); ++i)
      for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Marker", take.markers[i].name, std::to_string(i + 1), "Position", a});
    out << ",Type";
    for (const auto& c : cols) out << ',' << c.type;
    out << "\n,Name";
    for (const auto& c : cols) out << ',' << c.name;
    out << "\n,ID";
    for (const auto& c : cols) out << ',' << c.id;
    out << "\n,";
    for (const auto& c : cols) out << ',' << c.prop;
    out << "\nFrame,Time (Seconds)";
    for (const auto& c : cols) out << ',' << c.axis;
    out << '\n';
  }

  void write(size_t n, const PointBlock& points) override {
    const Take& take = take_;
    if (n > take.frames - written_)
      fail_file(file_.path(), "writing " + std::to_string(n) + " frames more than the " + std::to_string(take.frames) + " declared");
    const size_t npts = take.markers.size();
    // A block of frames at a time: the points come track by track, the lines frame by frame.
    const size_t block = std::max<size_t>(1, std::min<size_t>(256, (4u << 20) / std::max<size_t>(npts * sizeof(Vec3), 1)));
    std::vector<Vec3> p(block * npts);
    std::string line;
    auto num = [&](double v) {
      line.push_back(',');
      if (std::isfinite(v)) io::append_fixed(line, v, 6);
    };
    auto gap = [&](int k) { line.append(static_cast<size_t>(k), ','); };
    for (size_t done = 0; done < n;) {
      const size_t f0 = written_ + done, nb = std::min(block, n - done);
      for (size_t i = 0; i < npts; ++i) points(i, f0, nb, p.data() + i * nb);
      for (size_t j = 0; j < nb; ++j) {
        const size_t f = f0 + j;
        line = std::to_string(f);
        num(take.start_time + f / take.rate);
        for (const auto& b : take.rigid_bodies) {
          if (b.valid[f]) {
            const auto& q = b.world_T_body[f];
            num(q.q.x()), num(q.q.y()), num(q.q.z()), num(q.q.w());
            num(q.t.x()), num(q.t.y()), num(q.t.z());
            num(b.mean_error[f]);
            for (const auto& d : b.definition) {
              const Vec3 e = q * d.p_body;
              num(e.x()), num(e.y()), num(e.z()), num(1.0);
            }
          } else {
            gap(8 + 4 * static_cast<int>(b.definition.size()));
          }
        }
        for (size_t i = 0; i < npts; ++i) {
          const Vec3& m = p[i * nb + j];
          if (finite(m)) num(m.x()), num(m.y()), num(m.z());
          else gap(3);
        }
        line.push_back('\n');
        file_.out() << line;
      }
      done += nb;
    }
    written_ += n;
    if (!file_.out()) fail_file(file_.path(), "write failed");
  }

  void close() override {
    if (written_ != take_.frames)
      fail_file(file_.path(), std::to_string(written_) + " of the " + std::to_string(take_.frames) + " frames declared were written");
    file_.commit();
  }

 private:
  io::PartFile file_;
  const Take& take_;
};

}  // namespace

std::unique_ptr<TakeWriter> open_motive_csv_writer(const std::string& path, const Take& layout) {
  for (const auto& b : layout.rigid_bodies)
    if (b.world_T_body.size() != layout.frames || b.valid.size() != layout.frames || b.mean_error.size() != layout.frames)
      throw std::logic_error(path + ": rigid body '" + b.name + "' holds poses for " + std::to_string(b.world_T_body.size()) + " frames, the take " +
                             std::to_string(layout.frames));
  return std::make_unique<MotiveCsvWriter>(path, layout);
}

void write_motive_csv(const std::string& path, const Take& take) {
  write_all(*open_motive_csv_writer(path, take), take);
}

}  // namespace ft
