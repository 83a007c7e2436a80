#include <cstdio>
#include <random>

#include "commands.h"
#include "fingertrack/render/render.h"
#include "fingertrack/sim/grasps.h"
#include "fingertrack/sim/poses.h"
#include "fingertrack/io/truth.h"

namespace ft::cli {

namespace {
struct RenderArgs {
  std::string what = "poses", take, out, side = "right";
  std::vector<std::string> poses{"flat", "spread", "fist", "point", "pinch_index", "tripod", "lateral_pinch", "cylinder",
                                 "sphere", "hook", "ok", "peace", "thumbs_up", "claw", "count_three", "horns"};
  std::vector<double> lengths{0.19};
  int cols = 4;
};
}  // namespace

void add_render(CLI::App& app, Runner& run) {
  auto a = std::make_shared<RenderArgs>();
  auto* c = app.add_subcommand("render", "Draw pictures: 'poses' draws key poses of hands of given lengths; 'histograms' "
                                         "draws the joint-angle histograms of a simulated take (from its ground truth).");
  c->add_option("what", a->what, "poses or histograms")->check(CLI::IsMember({"poses", "histograms"}));
  c->add_option("--take", a->take, "for histograms: a take written by 'synth'");
  c->add_option("--poses", a->poses, "key poses to draw, or grasps as FAMILY:SIZE_CM (cylinder, sphere, handle, tool, pinch, tripod, lateral), e.g. cylinder:6,pinch:2")->delimiter(',');
  c->add_option("--hand-lengths", a->lengths, "hand lengths in metres; each pose is drawn for each")->delimiter(',');
  c->add_option("--side", a->side, "left or right")->check(CLI::IsMember({"left", "right"}));
  c->add_option("--cols", a->cols, "pictures per row")->check(CLI::PositiveNumber);
  c->add_option("-o,--output", a->out, "PNG file")->required();
  c->callback([a, &run]() {
    run = [a]() {
      if (a->what == "poses") {
        std::vector<render::HandView> views;
        for (double L : a->lengths) {
          const auto h = sim::nominal_hand(L, parse_side(a->side));
          const auto lib = sim::key_poses(h);
          for (const auto& name : a->poses) {
            char t[128];
            if (const auto colon = name.find(':'); colon != std::string::npos) {
              // A grasp: FAMILY:SIZE_CM.
              double size_cm = 0;
              try {
                size_cm = std::stod(name.substr(colon + 1));
              } catch (const std::exception&) {
                throw std::invalid_argument("--poses '" + name + "': expected FAMILY:SIZE_CM, e.g. cylinder:6");
              }
              std::mt19937_64 rng(1);
              const auto g = sim::make_grasp(h, sim::parse_grasp_family(name.substr(0, colon)), size_cm / 100, rng);
              std::snprintf(t, sizeof t, "%s, hand %.1f cm", g.name.c_str(), L * 100);
              views.push_back({t, h, g.q, true});
              continue;
            }
            const sim::KeyPose* k = sim::find_key_pose(lib, name);
            if (!k) throw std::invalid_argument("unknown key pose '" + name + "'");
            std::snprintf(t, sizeof t, "%s, %.1f cm", name.c_str(), L * 100);
            views.push_back({t, h, k->q, true});
          }
        }
        render::hand_grid_png(a->out, views, a->cols);
      } else {
        if (a->take.empty()) throw std::invalid_argument("render histograms needs --take");
        const Truth t = read_truth(a->take);
        const auto& lim = sim::joint_limits();
        std::vector<render::Histogram> hs;
        for (size_t d = 0; d < t.dof_names.size(); ++d) {
          render::Histogram h{t.dof_names[d], {}, lim.lo[d] * 180 / M_PI, lim.hi[d] * 180 / M_PI};
          for (const auto& r : t.dof) h.values.push_back(r[d] * 180 / M_PI);
          hs.push_back(std::move(h));
        }
        render::histograms_png(a->out, hs, 4);
      }
      std::printf("wrote %s\n", a->out.c_str());
      return 0;
    };
  });
}

}  // namespace ft::cli
