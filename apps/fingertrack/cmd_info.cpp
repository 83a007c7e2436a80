#include <algorithm>
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/topology.h"

namespace ft::cli {

namespace {
struct InfoArgs {
  std::string file, body = "Hand";
  std::vector<std::string> body_markers;
  double bvh_unit = 0.01;
  bool all = false;
};

void print_take(const Take& t, bool all) {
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
  for (const auto& m : t.markers) {
    if (!m.labelled && !all && shown >= 12) continue;
    if (!m.labelled) ++shown;
    const double vis = t.frames ? 100.0 * m.visible_frames() / t.frames : 0;
    std::printf("  %-32s %8.1f%% %6zu\n", m.name.c_str(), vis, m.gap_count());
  }
  if (!all && unl > shown) std::printf("  ... %zu more unlabelled tracks (--all lists them)\n", unl - shown);
  if (unl) {
    double per_frame = 0;
    for (const auto& m : t.markers)
      if (!m.labelled) per_frame += m.visible_frames();
    std::printf("  unlabelled markers per frame: %.2f on average\n", t.frames ? per_frame / t.frames : 0);
  }
  std::printf("rigid bodies: %zu\n", t.rigid_bodies.size());
  for (const auto& b : t.rigid_bodies) {
    double err = 0;
    size_t n = 0;
    for (size_t f = 0; f < t.frames; ++f)
      if (b.valid[f] && std::isfinite(b.mean_error[f])) err += b.mean_error[f], ++n;
    std::printf("  %s (id %d, pose from %s): tracked in %.1f%% of frames, mean marker error %s\n", b.name.c_str(), b.id,
                b.origin.c_str(), t.frames ? 100.0 * b.valid_frames() / t.frames : 0,
                n ? (std::to_string(err / n * 1000).substr(0, 6) + " mm").c_str() : "n/a");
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
      print_take(read_take(a->file, o), a->all);
      return 0;
    };
  });
}

}  // namespace ft::cli
