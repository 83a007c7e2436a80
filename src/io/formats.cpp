#include "fingertrack/io/formats.h"

#include <fstream>
#include <stdexcept>

#include "fingertrack/io/bvh.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/input.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/core/topology.h"

namespace ft {

std::string file_extension(const std::string& path) {
  const auto dot = path.rfind('.');
  if (dot == std::string::npos || path.find('/', dot) != std::string::npos) return "";
  std::string e = path.substr(dot + 1);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

namespace {

std::string sniff(const std::string& path) {
  check_input_file(path, UINT64_MAX, "a take");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_file(path, "cannot open file");
  char head[32] = {};
  in.read(head, sizeof head);
  const std::string s(head, static_cast<size_t>(in.gcount()));
  if (s.size() > 1 && static_cast<unsigned char>(s[1]) == 0x50) return "c3d";
  if (s.rfind("Format Version", 0) == 0) return "csv";
  if (s.rfind("HIERARCHY", 0) == 0) return "bvh";
  if (s.rfind("NO_OF_FRAMES", 0) == 0) return "tsv";
  return "";
}
}  // namespace

Take read_take(const std::string& path, const ReadOptions& opt) {
  std::string ext = file_extension(path);
  if (ext != "c3d" && ext != "csv" && ext != "tsv" && ext != "bvh") ext = sniff(path);
  Take t;
  if (ext == "c3d") t = read_c3d(path, opt.progress);
  else if (ext == "csv") t = read_motive_csv(path, opt.progress);
  else if (ext == "tsv") t = read_qualisys_tsv(path, opt.progress);
  else if (ext == "bvh") t = bvh_to_take(read_bvh(path), opt.bvh_unit_m, path);
  else fail_file(path, "unknown format: expected .c3d, .csv (Motive), .tsv (Qualisys) or .bvh");

  // No stored pose: solve the rigid body from its markers.
  if (!t.find_rigid_body(opt.rigid_body_name)) {
    const std::vector<std::string> names = opt.rigid_body_markers.empty() ? default_rigid_body_markers(t) : opt.rigid_body_markers;
    if (!names.empty()) {
      try {
        t.rigid_bodies.push_back(solve_rigid_body(t, opt.rigid_body_name, names));
      } catch (const std::invalid_argument& e) {
        fail_file(path, e.what());
      }
    }
  }
  return t;
}

std::vector<std::string> default_rigid_body_markers(const Take& t) {
  std::vector<std::string> names;
  for (const auto& m : t.markers) {
    const auto n = strip_prefix(m.name);
    if (n.size() > 5 && iequals(n.substr(0, 5), "hand_") && !joint_from_label(n)) names.emplace_back(m.name);
  }
  if (names.size() < 3) names.clear();
  return names;
}

void write_take(const std::string& path, const Take& take) {
  write_all(*open_take_writer(path, take), take);
}

void write_all(TakeWriter& w, const Take& take) {
  take.check_consistent();
  w.write(take.frames - w.written(), points_of(take));
  w.close();
}

PointBlock points_of(const Take& take) {
  return [&take](size_t i, size_t f0, size_t n, Vec3* out) {
    const auto& t = take.markers[i].p;
    for (size_t j = 0; j < n; ++j) out[j] = t[f0 + j];
  };
}

std::unique_ptr<TakeWriter> open_take_writer(const std::string& path, const Take& layout) {
  const std::string ext = file_extension(path);
  if (ext == "c3d") return open_c3d_writer(path, layout);
  if (ext == "csv") return open_motive_csv_writer(path, layout);
  fail_file(path, "cannot write this format: use .c3d or .csv (Motive 1.23); BVH comes from 'synth' and 'solve'");
}

}  // namespace ft
