#include "fingertrack/io/bvh.h"

#include <numbers>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/topology.h"
#include "text.h"

namespace ft {

size_t Bvh::channel_count() const {
  size_t n = 0;
  for (const auto& j : joints) n += j.channels.size();
  return n;
}

namespace {

// A token as an error message quotes it: a corrupt file may hold one of megabytes.
std::string quoted(const std::string& t) { return "'" + (t.size() > 40 ? t.substr(0, 37) + "..." : t) + "'"; }

struct Tokens {
  std::string path;
  std::vector<std::pair<std::string, size_t>> tok;  // token, line
  size_t i = 0;
  bool done() const { return i >= tok.size(); }
  size_t line() const { return i < tok.size() ? tok[i].second : (tok.empty() ? 1 : tok.back().second); }
  const std::string& next(const char* what) {
    if (done()) fail_at_line(path, line(), std::string("file ends where ") + what + " was expected");
    return tok[i++].first;
  }
  void expect(const char* s) {
    const size_t l = line();
    const auto& t = next(s);
    if (t != s) fail_at_line(path, l, "expected '" + std::string(s) + "', found " + quoted(t));
  }
  double number(const char* what) {
    const size_t l = line();
    const auto& t = next(what);
    double v;
    if (!io::parse_double(t, v) || !std::isfinite(v)) fail_at_line(path, l, std::string(what) + ": " + quoted(t) + " is not a number");
    return v;
  }
};

bool valid_channel(const std::string& c) {
  for (const char* k : {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"})
    if (c == k) return true;
  return false;
}

// A hand has 25 joints, a full body with fingers about 70; more is not a skeleton for us, and
// positions take frames x joints x 24 bytes.
constexpr size_t kMaxJoints = 100000;
constexpr uint64_t kMaxPoints = 1ull << 28;

// One ROOT and everything below it. Iterative, with the open joints on a stack of our own:
// nesting depth costs heap, never the call stack (20,000 nested JOINTs crashed a recursive parser).
void parse_root(Tokens& t, Bvh& b, const std::string& root_name) {
  struct Open {
    int joint;
    bool end_site;
  };
  std::vector<Open> open;
  auto begin_joint = [&](int parent, bool end_site, const std::string& name) {
    if (b.joints.size() >= kMaxJoints) fail_at_line(t.path, t.line(), "more than " + std::to_string(kMaxJoints) + " joints: not a skeleton fingertrack reads");
    BvhJoint j;
    j.name = name;
    j.parent = parent;
    j.end_site = end_site;
    t.expect("{");
    t.expect("OFFSET");
    for (int a = 0; a < 3; ++a) j.offset[a] = t.number("OFFSET value");
    if (!end_site) {
      t.expect("CHANNELS");
      const size_t l = t.line();
      const double n = t.number("channel count");
      if (n < 0 || n > 6 || n != std::floor(n)) fail_at_line(t.path, l, "channel count must be 0 to 6");
      for (int c = 0; c < static_cast<int>(n); ++c) {
        const size_t cl = t.line();
        const auto& ch = t.next("a channel name");
        if (!valid_channel(ch)) fail_at_line(t.path, cl, "unknown channel " + quoted(ch));
        j.channels.push_back(ch);
      }
    }
    open.push_back({static_cast<int>(b.joints.size()), end_site});
    b.joints.push_back(std::move(j));
  };
  begin_joint(-1, false, root_name);
  while (!open.empty()) {
    const size_t l = t.line();
    const std::string& k = t.next("JOINT, End or '}'");
    if (k == "}") {
      open.pop_back();
      continue;
    }
    const Open top = open.back();
    if (top.end_site) fail_at_line(t.path, l, "an End Site cannot have children");
    if (k == "JOINT") {
      const std::string child = t.next("a joint name");
      begin_joint(top.joint, false, child);
    } else if (k == "End") {
      t.expect("Site");
      begin_joint(top.joint, true, b.joints[top.joint].name + "_End");
    } else {
      fail_at_line(t.path, l, "expected JOINT, End Site or '}', found " + quoted(k));
    }
  }
}

Mat3 axis_rot(char axis, double deg) {
  const double a = deg * std::numbers::pi / 180.0;
  const Vec3 ax = axis == 'X' ? Vec3::UnitX() : axis == 'Y' ? Vec3::UnitY() : Vec3::UnitZ();
  return Eigen::AngleAxisd(a, ax).toRotationMatrix();
}

}  // namespace

Bvh read_bvh(const std::string& path) {
  const auto lines = io::read_lines(path);
  Tokens t;
  t.path = path;
  size_t motion_line = 0;
  for (size_t l = 0; l < lines.size() && !motion_line; ++l) {
    std::istringstream ss(lines[l]);
    std::string w;
    while (ss >> w) {
      if (w == "MOTION") {
        motion_line = l + 1;
        break;
      }
      t.tok.push_back({w, l + 1});
    }
  }
  if (!motion_line) fail_at_line(path, lines.size(), "no MOTION section");
  Bvh b;
  t.expect("HIERARCHY");
  while (!t.done()) {
    t.expect("ROOT");
    const std::string name = t.next("a root name");
    parse_root(t, b, name);
  }
  if (b.joints.empty()) fail_at_line(path, motion_line, "no ROOT joint");
  size_t ch = 0;
  for (auto& j : b.joints) j.first_channel = ch, ch += j.channels.size();
  // MOTION: "Frames: N", "Frame Time: T", rows.
  size_t l = motion_line;
  auto header_value = [&](const char* key) {
    while (l < lines.size() && io::trim(lines[l]).empty()) ++l;
    if (l >= lines.size()) fail_at_line(path, l, std::string("file ends before '") + key + "'");
    const std::string s(io::trim(lines[l]));
    if (s.rfind(key, 0) != 0) fail_at_line(path, l + 1, std::string("expected '") + key + "'");
    double v;
    if (!io::parse_double(s.substr(std::string(key).size()), v)) fail_at_line(path, l + 1, std::string("bad value after '") + key + "'");
    ++l;
    return v;
  };
  const size_t frames_line = l + 1;
  const double frames = header_value("Frames:");
  if (!(frames >= 0) || frames != std::floor(frames) || frames > 1e9) fail_at_line(path, frames_line, "Frames: must be a whole number of frames");
  if (static_cast<uint64_t>(frames) * b.joints.size() > kMaxPoints)
    fail_at_line(path, frames_line, std::to_string(static_cast<uint64_t>(frames)) + " frames of " + std::to_string(b.joints.size()) +
                                        " joints: more than the " + std::to_string(kMaxPoints) + " joint positions fingertrack reads from one BVH");
  b.frame_time = header_value("Frame Time:");
  if (!(b.frame_time > 0)) fail_at_line(path, l, "Frame Time must be positive");
  for (; l < lines.size(); ++l) {
    if (io::trim(lines[l]).empty()) continue;
    std::istringstream ss(lines[l]);
    std::vector<double> row;
    std::string w;
    while (ss >> w) {
      double v;
      if (!io::parse_double(w, v) || !std::isfinite(v)) fail_at_line(path, l + 1, quoted(w) + " is not a number");
      row.push_back(v);
    }
    if (row.size() != ch)
      fail_at_line(path, l + 1, "motion row has " + std::to_string(row.size()) + " values, the hierarchy has " + std::to_string(ch) + " channels");
    if (b.motion.size() == static_cast<size_t>(frames))
      fail_at_line(path, l + 1, "more motion rows than the " + std::to_string(static_cast<size_t>(frames)) + " that Frames: says");
    b.motion.push_back(std::move(row));
  }
  if (static_cast<size_t>(frames) != b.motion.size())
    fail_at_line(path, lines.size(), "Frames: says " + std::to_string(static_cast<size_t>(frames)) + ", the file holds " +
                                         std::to_string(b.motion.size()) + " rows (truncated?)");
  return b;
}

void write_bvh(const std::string& path, const Bvh& b) {
  std::ofstream out(path);
  if (!out) fail_file(path, "cannot create file");
  out << "HIERARCHY\n";
  std::vector<int> depth(b.joints.size(), 0);
  auto close_to = [&](int from_depth, int to_depth) {
    for (int d = from_depth; d >= to_depth; --d) out << std::string(2 * d, ' ') << "}\n";
  };
  int prev_depth = -1;
  for (size_t i = 0; i < b.joints.size(); ++i) {
    const auto& j = b.joints[i];
    depth[i] = j.parent < 0 ? 0 : depth[j.parent] + 1;
    if (prev_depth >= depth[i]) close_to(prev_depth, depth[i]);
    const std::string ind(2 * depth[i], ' ');
    if (j.parent < 0) out << "ROOT " << j.name << "\n";
    else if (j.end_site) out << ind << "End Site\n";
    else out << ind << "JOINT " << j.name << "\n";
    out << ind << "{\n" << ind << "  OFFSET " << io::fixed(j.offset.x(), 6) << ' ' << io::fixed(j.offset.y(), 6) << ' ' << io::fixed(j.offset.z(), 6) << '\n';
    if (!j.end_site) {
      out << ind << "  CHANNELS " << j.channels.size();
      for (const auto& c : j.channels) out << ' ' << c;
      out << '\n';
    }
    prev_depth = depth[i];
  }
  close_to(prev_depth, 0);
  out << "MOTION\nFrames: " << b.motion.size() << "\n";
  out << "Frame Time: " << io::fixed(b.frame_time, 8) << '\n';
  std::string line;
  for (const auto& row : b.motion) {
    line.clear();
    for (size_t k = 0; k < row.size(); ++k) {
      if (k) line.push_back(' ');
      io::append_fixed(line, row[k], 6);
    }
    line.push_back('\n');
    out << line;
  }
  if (!out) fail_file(path, "write failed");
}

std::vector<std::vector<Vec3>> bvh_positions(const Bvh& b) {
  std::vector<std::vector<Vec3>> out(b.motion.size(), std::vector<Vec3>(b.joints.size()));
  std::vector<Mat3> r(b.joints.size());
  std::vector<Vec3> p(b.joints.size());
  for (size_t f = 0; f < b.motion.size(); ++f) {
    const auto& row = b.motion[f];
    for (size_t i = 0; i < b.joints.size(); ++i) {
      const auto& j = b.joints[i];
      Vec3 trans = j.offset;
      Mat3 rot = Mat3::Identity();
      for (size_t c = 0; c < j.channels.size(); ++c) {
        const auto& ch = j.channels[c];
        const double v = row[j.first_channel + c];
        if (ch[1] == 'p') {
          // A position channel replaces the OFFSET's component (the joint's translation from its
          // parent), as Blender's importer and MotionBuilder read it.
          trans[ch[0] - 'X'] = v;
        } else {
          rot = rot * axis_rot(ch[0], v);
        }
      }
      if (j.parent < 0) {
        r[i] = rot;
        p[i] = trans;
      } else {
        p[i] = p[j.parent] + r[j.parent] * trans;
        r[i] = r[j.parent] * rot;
      }
      out[f][i] = p[i];
    }
  }
  return out;
}

Take bvh_to_take(const Bvh& b, double unit_m, const std::string& source) {
  Take t;
  t.source = source;
  t.format = "bvh";
  t.rate = 1.0 / b.frame_time;
  t.frames = b.motion.size();
  const auto pos = bvh_positions(b);
  for (size_t i = 0; i < b.joints.size(); ++i) {
    // An End Site has no name in BVH; below a finger's last joint it is the fingertip (solve's
    // BVHs before the tip became a joint), below a tip the end of the tip's stub bone.
    std::string name = b.joints[i].name;
    if (b.joints[i].end_site && b.joints[i].parent >= 0)
      if (const auto j = joint_from_label(b.joints[b.joints[i].parent].name); j)
        name = joint_level(*j) == kTipLevel - 1 ? joint_name(*j + 1) : joint_name(*j) + "_End";
    MarkerTrack m{name, true, TrackPoints(t.frames)};
    for (size_t f = 0; f < t.frames; ++f) m.p.set(f, pos[f][i] * unit_m);
    t.markers.push_back(std::move(m));
  }
  t.meta["bvh_unit_m"] = std::to_string(unit_m);
  return t;
}

}  // namespace ft
