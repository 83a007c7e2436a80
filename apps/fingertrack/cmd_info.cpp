#include <algorithm>
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/core/topology.h"

namespace ft::cli {

namespace {
struct InfoArgs {
  std::string file, body = "Hand";
  std::vector<std::string> body_markers;
  double bvh_unit = 0.01;
  bool all = false;
};

// What info prints of a take: its layout (names, rate, rigid bodies' definitions, meta) and
// counts per marker and rigid body, gathered from a take in memory or a file block by block.
struct Summary {
  std::vector<size_t> visible, gaps;      // per marker
  std::vector<size_t> body_valid;         // per rigid body: frames with a pose
  std::vector<double> body_err;           // and the sum of their mean marker errors
  std::vector<size_t> body_err_n;
};

// Frames 0 .. n-1 of a rigid body's poses into body b's counts.
void count_body(const RigidBodyTrack& body, size_t n, size_t b, Summary& s) {
  for (size_t f = 0; f < n; ++f)
    if (body.valid[f]) {
      ++s.body_valid[b];
      if (std::isfinite(body.mean_error[f])) s.body_err[b] += body.mean_error[f], ++s.body_err_n[b];
    }
}

Summary summarise(const Take& t) {
  Summary s{{}, {}, std::vector<size_t>(t.rigid_bodies.size()), std::vector<double>(t.rigid_bodies.size()), std::vector<size_t>(t.rigid_bodies.size())};
  for (const auto& m : t.markers) s.visible.push_back(m.visible_frames()), s.gaps.push_back(m.gap_count());
  for (size_t b = 0; b < t.rigid_bodies.size(); ++b) count_body(t.rigid_bodies[b], t.frames, b, s);
  return s;
}

// A C3D a block of frames at a time (nothing of its frames held): the same counts, with the
// poses of the rigid bodies it defines solved block by block.
Summary summarise_c3d(C3dReader& r) {
  const Take& L = r.layout();
  const size_t nb = L.rigid_bodies.size();
  Summary s{{}, {}, std::vector<size_t>(nb), std::vector<double>(nb), std::vector<size_t>(nb)};
  std::vector<GapCounter> count(L.markers.size());
  std::vector<size_t> all(L.markers.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<std::vector<size_t>> cols;
  for (const auto& b : L.rigid_bodies) cols.push_back(body_marker_columns(L, b));
  const size_t block = std::max<size_t>(1, std::min<size_t>(r.chunk_frames(), 4096));
  std::vector<Vec3> buf;
  Progress shown("info", L.frames);
  for (size_t f0 = 0; f0 < L.frames; f0 += block) {
    shown.step("reading", f0);
    const size_t n = std::min(block, L.frames - f0);
    buf.resize(all.size() * n);
    r.read(f0, n, all, buf.data());
    for (size_t i = 0; i < all.size(); ++i)
      for (size_t k = 0; k < n; ++k) count[i].add(finite(buf[i * n + k]));
    // The block as a take of the bodies' markers only, to solve their poses as read_c3d does.
    for (size_t b = 0; b < nb; ++b) {
      Take blk;
      blk.frames = n;
      for (const size_t c : cols[b]) {
        MarkerTrack m{L.markers[c].name, L.markers[c].labelled, TrackPoints(n)};
        for (size_t k = 0; k < n; ++k) m.p.set(k, buf[c * n + k]);
        blk.markers.push_back(std::move(m));
      }
      RigidBodyTrack body = L.rigid_bodies[b];
      resolve_from_definition(blk, body);
      count_body(body, n, b, s);
    }
  }
  for (const auto& c : count) s.visible.push_back(c.visible), s.gaps.push_back(c.gaps);
  return s;
}

void print_take(const Take& t, const Summary& s, bool all) {
  std::printf("file:        %s\n", t.source.c_str());
  std::printf("format:      %s\n", t.format.c_str());
  std::printf("frames:      %zu at %g Hz (%.3f s, starting at %.4f s)\n", t.frames, t.rate, t.frames / t.rate, t.start_time);
  const auto u = t.meta.find("units");
  std::printf("units:       %s in the file, metres here\n", u != t.meta.end() ? u->second.c_str() : "m");
  size_t lab = 0, unl = 0;
  for (const auto& m : t.markers) (m.labelled ? lab : unl)++;
  std::printf("markers:     %zu labelled, %zu unlabelled tracks\n", lab, unl);
  std::printf("  %-32s %9s %6s\n", "name", "visible", "gaps");
  size_t shown = 0;
  for (size_t i = 0; i < t.markers.size(); ++i) {
    const auto& m = t.markers[i];
    if (!m.labelled && !all && shown >= 12) continue;
    if (!m.labelled) ++shown;
    const double vis = t.frames ? 100.0 * s.visible[i] / t.frames : 0;
    std::printf("  %-32s %8.1f%% %6zu\n", m.name.c_str(), vis, s.gaps[i]);
  }
  if (!all && unl > shown) std::printf("  ... %zu more unlabelled tracks (--all lists them)\n", unl - shown);
  if (unl) {
    double per_frame = 0;
    for (size_t i = 0; i < t.markers.size(); ++i)
      if (!t.markers[i].labelled) per_frame += s.visible[i];
    std::printf("  unlabelled markers per frame: %.2f on average\n", t.frames ? per_frame / t.frames : 0);
  }
  std::printf("rigid bodies: %zu\n", t.rigid_bodies.size());
  for (size_t k = 0; k < t.rigid_bodies.size(); ++k) {
    const auto& b = t.rigid_bodies[k];
    std::printf("  %s (id %d, pose from %s): tracked in %.1f%% of frames, mean marker error %s\n", b.name.c_str(), b.id,
                b.origin.c_str(), t.frames ? 100.0 * s.body_valid[k] / t.frames : 0,
                s.body_err_n[k] ? (std::to_string(s.body_err[k] / s.body_err_n[k] * 1000).substr(0, 6) + " mm").c_str() : "n/a");
    for (const auto& d : b.definition)
      std::printf("    %-12s at (%7.2f, %7.2f, %7.2f) mm in the body frame\n", d.name.c_str(), d.p_body.x() * 1000,
                  d.p_body.y() * 1000, d.p_body.z() * 1000);
  }
  for (const auto& [k, v] : t.meta)
    if (k != "units") std::printf("meta: %s = %s\n", k.c_str(), v.size() > 100 ? (v.substr(0, 100) + "...").c_str() : v.c_str());
}
}  // namespace

void add_info(CLI::App& app, Runner& run) {
  auto a = std::make_shared<InfoArgs>();
  auto* c = app.add_subcommand("info", "Summarise a take (C3D, Motive CSV, Qualisys TSV, BVH): frames, rate, units, "
                                       "markers with their gaps, rigid bodies.");
  c->add_option("file", a->file, "the take")->required();
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->add_option("--rigid-body-markers", a->body_markers,
                "markers to solve the rigid body from when the file stores no pose (default: hand_* markers)")
      ->delimiter(',');
  c->add_option("--bvh-unit", a->bvh_unit, "metres per BVH unit (default 0.01: centimetres)");
  c->add_flag("--all", a->all, "list every unlabelled track");
  c->callback([a, &run]() {
    run = [a]() {
      ReadOptions o;
      o.rigid_body_name = a->body;
      o.rigid_body_markers = a->body_markers;
      o.bvh_unit_m = a->bvh_unit;
      // A C3D whose rigid bodies, if any, it defines itself is read block by block: memory bounded
      // by a block, whatever the take's length. Others (and a C3D whose body is solved from
      // hand_* markers, which needs the whole take) are read whole.
      const std::string ext = file_extension(a->file);
      if (ext == "c3d") {
        C3dReader r(a->file);
        const Take& L = r.layout();
        const bool solved_from_markers = !L.find_rigid_body(a->body) && !(a->body_markers.empty() ? default_rigid_body_markers(L) : a->body_markers).empty();
        if (!solved_from_markers) {
          print_take(L, summarise_c3d(r), a->all);
          return 0;
        }
      }
      const Take t = read_take_shown("info", a->file, o);
      print_take(t, summarise(t), a->all);
      return 0;
    };
  });
}

}  // namespace ft::cli
