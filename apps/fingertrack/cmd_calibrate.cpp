#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fingertrack/features.h"
#include "fingertrack/formats.h"

namespace ft::cli {

namespace {
struct CalibArgs {
  std::string in, out, body = "Hand";
  double seconds = 0;
};
}  // namespace

void add_calibrate(CLI::App& app, Runner& run) {
  auto a = std::make_shared<CalibArgs>();
  auto* c = app.add_subcommand("calibrate", "Estimate the rigid body's mounting (rotation) and the hand scale from a few seconds "
                                            "of a flat, open hand: the fingertips' plane gives the back of the hand, their "
                                            "centroid the finger direction. Writes calibration.json for solve and the C API.");
  c->add_option("input", a->in, "take of a flat, open hand (live5 cloud or labelled markers, with the rigid body)")->required();
  c->add_option("-o,--output", a->out, "calibration file, e.g. MODELDIR/calibration.json")->required();
  c->add_option("--seconds", a->seconds, "use only the first seconds of the take (0: all)");
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->callback([a, &run]() {
    run = [a]() {
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      const Take t = read_take(a->in, ro);
      const auto bi = t.find_rigid_body(a->body);
      if (!bi) throw std::invalid_argument(a->in + ": no rigid body '" + a->body + "'");
      const auto& b = t.rigid_bodies[*bi];
      const size_t frames = a->seconds > 0 ? std::min(t.frames, static_cast<size_t>(a->seconds * t.rate)) : t.frames;
      std::vector<Vec3> pts;
      std::vector<double> radii;
      size_t used = 0;
      for (size_t f = 0; f < frames; ++f) {
        if (!b.valid[f]) continue;
        const Pose h = b.world_T_body[f].inverse();
        std::vector<Vec3> tips;
        for (const auto& m : t.markers) {
          if (!finite(m.p[f])) continue;
          const auto n = m.name;
          const bool tip = !m.labelled || (n.size() > 4 && (n.substr(n.size() - 4) == "_Tip" || n.substr(n.size() - 4) == "_tip"));
          if (!tip) continue;
          const Vec3 p = h * m.p[f];
          if (p.norm() > 0.05 && p.norm() < 0.3) tips.push_back(p);
        }
        if (tips.size() != 5) continue;
        ++used;
        double r = 0;
        for (const auto& p : tips) pts.push_back(p), r = std::max(r, p.norm());
        radii.push_back(r);
      }
      if (used < 10) throw std::invalid_argument(a->in + ": fewer than 10 frames show the rigid body and exactly five fingertips");
      Vec3 cen = Vec3::Zero();
      for (const auto& p : pts) cen += p;
      cen /= static_cast<double>(pts.size());
      Eigen::MatrixXd m(3, static_cast<long>(pts.size()));
      for (size_t i = 0; i < pts.size(); ++i) {
        const Vec3 d = pts[i] - cen;  // element-wise: GCC 12 misreads Eigen's packet store into a column as out of bounds
        for (int k = 0; k < 3; ++k) m(k, static_cast<long>(i)) = d[k];
      }
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU);
      Vec3 n = svd.matrixU().col(2);
      if (n.dot(-cen) < 0) n = -n;  // dorsal: towards the rigid body on the back of the hand
      Vec3 x = cen - cen.dot(n) * n;
      x.normalize();
      const Vec3 z = x.cross(n);
      Mat3 r;
      r << x, n, z;  // hand axes in the body frame: body_T_hand's rotation
      Pose body_T_hand{Quat(r).normalized(), Vec3::Zero()};
      const Pose hand_T_body = body_T_hand.inverse();
      double res = 0;
      for (const auto& p : pts) res += std::pow((p - cen).dot(n), 2);
      res = std::sqrt(res / pts.size());
      const double scale = hand_scale_from_radii(radii);
      nlohmann::json j;
      j["hand_T_body"] = {{"q_xyzw", {hand_T_body.q.x(), hand_T_body.q.y(), hand_T_body.q.z(), hand_T_body.q.w()}},
                          {"t", {hand_T_body.t.x(), hand_T_body.t.y(), hand_T_body.t.z()}}};
      j["scale_m"] = scale;
      j["plane_residual_m"] = res;
      j["frames"] = used;
      j["source"] = a->in;
      j["note"] = "rotation from the fingertips' plane and direction; translation assumed zero (rigid body at mid-back)";
      std::ofstream out(a->out);
      if (!out) throw std::runtime_error(a->out + ": cannot create file");
      out << j.dump(1) << '\n';
      std::printf("calibrated from %zu frames: scale %.1f mm, mounting rotation %.1f degrees, fingertips %.1f mm rms off their plane\n",
                  used, scale * 1000, Eigen::AngleAxisd(hand_T_body.q).angle() * 180 / M_PI, res * 1000);
      std::printf("wrote %s\n", a->out.c_str());
      return 0;
    };
  });
}

}  // namespace ft::cli
