#include "fingertrack/core/rigid.h"

#include <Eigen/SVD>
#include <algorithm>
#include <stdexcept>

#include "fingertrack/core/topology.h"

namespace ft {

RigidFit fit_rigid(const std::vector<Vec3>& p_body, const std::vector<Vec3>& p_world) {
  RigidFit fit;
  const size_t n = std::min(p_body.size(), p_world.size());
  Vec3 cb = Vec3::Zero(), cw = Vec3::Zero();
  int used = 0;
  for (size_t i = 0; i < n; ++i)
    if (finite(p_world[i]) && finite(p_body[i])) {
      cb += p_body[i];
      cw += p_world[i];
      ++used;
    }
  fit.used = used;
  if (used < 3) return fit;
  cb /= used;
  cw /= used;
  Mat3 h = Mat3::Zero();
  for (size_t i = 0; i < n; ++i)
    if (finite(p_world[i]) && finite(p_body[i])) h += (p_body[i] - cb) * (p_world[i] - cw).transpose();
  Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Three collinear markers leave the rotation about their line undetermined.
  if (svd.singularValues()(1) < 1e-12 * std::max(1.0, svd.singularValues()(0))) return fit;
  Mat3 v = svd.matrixV(), u = svd.matrixU();
  Mat3 d = Mat3::Identity();
  d(2, 2) = (v * u.transpose()).determinant() < 0 ? -1.0 : 1.0;  // a reflection is not a pose
  const Mat3 r = v * d * u.transpose();
  fit.world_T_body.q = Quat(r).normalized();
  fit.world_T_body.t = cw - r * cb;
  double ss = 0;
  for (size_t i = 0; i < n; ++i)
    if (finite(p_world[i]) && finite(p_body[i])) ss += (fit.world_T_body * p_body[i] - p_world[i]).squaredNorm();
  fit.rms = std::sqrt(ss / used);
  fit.ok = true;
  return fit;
}

std::vector<BodyMarker> define_body(const std::vector<std::string>& names, const std::vector<Vec3>& p_world) {
  if (names.size() != p_world.size() || names.size() < 3)
    throw std::invalid_argument("a rigid body needs at least three markers");
  Vec3 c = Vec3::Zero();
  for (const auto& p : p_world) c += p;
  c /= static_cast<double>(p_world.size());
  Vec3 x = (p_world[0] - c).normalized();
  Vec3 y = (p_world[1] - c).cross(p_world[2] - c);
  if (y.norm() < 1e-9) throw std::invalid_argument("the rigid body's first three markers are collinear");
  y = (y - y.dot(x) * x).normalized();
  const Vec3 z = x.cross(y);
  Mat3 r;
  r << x, y, z;  // columns: body axes in world
  std::vector<BodyMarker> def;
  for (size_t i = 0; i < names.size(); ++i) def.push_back({names[i], r.transpose() * (p_world[i] - c)});
  return def;
}

namespace {
std::vector<size_t> marker_columns(const Take& take, const std::string& body, const std::vector<BodyMarker>& def) {
  std::vector<size_t> cols;
  for (const auto& m : def) {
    auto idx = take.find_marker(body + ":" + m.name);
    // find_marker strips prefixes, so prefer an exact "<body>:<marker>" label when present.
    for (size_t i = 0; i < take.markers.size(); ++i)
      if (iequals(take.markers[i].name, body + ":" + m.name)) idx = i;
    if (!idx) throw std::invalid_argument("rigid body '" + body + "': marker '" + m.name + "' is not in the take");
    cols.push_back(*idx);
  }
  return cols;
}
}  // namespace

std::vector<bool> rigid_body_markers(const Take& take, const std::string& body) {
  std::vector<bool> own(take.markers.size(), false);
  for (const auto& b : take.rigid_bodies) {
    if (!body.empty() && b.name != body) continue;
    for (const auto& d : b.definition)
      for (size_t i = 0; i < take.markers.size(); ++i)
        own[i] = own[i] || iequals(take.markers[i].name, d.name) || iequals(take.markers[i].name, b.name + ":" + d.name);
  }
  return own;
}

std::vector<size_t> body_marker_columns(const Take& take, const RigidBodyTrack& body) { return marker_columns(take, body.name, body.definition); }

void resolve_from_definition(const Take& take, RigidBodyTrack& body) {
  const auto cols = marker_columns(take, body.name, body.definition);
  std::vector<Vec3> pb, pw(cols.size());
  for (const auto& m : body.definition) pb.push_back(m.p_body);
  body.world_T_body.assign(take.frames, Pose{});
  body.valid.assign(take.frames, 0);
  body.mean_error.assign(take.frames, kNaN);
  for (size_t f = 0; f < take.frames; ++f) {
    for (size_t k = 0; k < cols.size(); ++k) pw[k] = take.markers[cols[k]].p[f];
    const auto fit = fit_rigid(pb, pw);
    if (!fit.ok) continue;
    body.world_T_body[f] = fit.world_T_body;
    body.valid[f] = 1;
    body.mean_error[f] = fit.rms;
  }
}

RigidBodyTrack solve_rigid_body(const Take& take, const std::string& body_name,
                                const std::vector<std::string>& marker_names) {
  if (marker_names.size() < 3) throw std::invalid_argument("a rigid body needs at least three markers");
  std::vector<size_t> cols;
  for (const auto& n : marker_names) {
    const auto idx = take.find_marker(n);
    if (!idx) throw std::invalid_argument("rigid-body marker '" + n + "' is not in the take");
    cols.push_back(*idx);
  }
  // Median pairwise distances describe the body's true shape; the frame that matches
  // them best (all markers visible) defines it, so one bad frame cannot.
  const size_t m = cols.size();
  std::vector<size_t> full;
  for (size_t f = 0; f < take.frames; ++f) {
    bool all = true;
    for (auto c : cols) all = all && finite(take.markers[c].p[f]);
    if (all) full.push_back(f);
  }
  if (full.empty()) throw std::invalid_argument("no frame shows all markers of rigid body '" + body_name + "'");
  std::vector<double> med;
  for (size_t a = 0; a < m; ++a)
    for (size_t b = a + 1; b < m; ++b) {
      std::vector<double> d;
      for (size_t f = 0; f < full.size(); f += std::max<size_t>(1, full.size() / 2000))
        d.push_back((take.markers[cols[a]].p[full[f]] - take.markers[cols[b]].p[full[f]]).norm());
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      med.push_back(d[d.size() / 2]);
    }
  size_t best = full[0];
  double best_cost = 1e300;
  for (size_t f : full) {
    double cost = 0;
    size_t k = 0;
    for (size_t a = 0; a < m; ++a)
      for (size_t b = a + 1; b < m; ++b, ++k) {
        const double e = (take.markers[cols[a]].p[f] - take.markers[cols[b]].p[f]).norm() - med[k];
        cost += e * e;
      }
    if (cost < best_cost) best_cost = cost, best = f;
  }
  std::vector<Vec3> pw;
  for (auto c : cols) pw.push_back(take.markers[c].p[best]);
  RigidBodyTrack body;
  body.name = body_name;
  std::vector<std::string> names;
  for (auto c : cols) names.push_back(std::string(strip_prefix(take.markers[c].name)));
  body.definition = define_body(names, pw);
  std::string origin = "fit:";
  for (size_t i = 0; i < names.size(); ++i) origin += (i ? "," : "") + names[i];
  body.origin = origin;
  // Fit against the markers found above (their labels may carry prefixes).
  std::vector<Vec3> pb;
  for (const auto& d : body.definition) pb.push_back(d.p_body);
  body.world_T_body.assign(take.frames, Pose{});
  body.valid.assign(take.frames, 0);
  body.mean_error.assign(take.frames, kNaN);
  std::vector<Vec3> frame(m);
  for (size_t f = 0; f < take.frames; ++f) {
    for (size_t k = 0; k < m; ++k) frame[k] = take.markers[cols[k]].p[f];
    const auto fit = fit_rigid(pb, frame);
    if (!fit.ok) continue;
    body.world_T_body[f] = fit.world_T_body;
    body.valid[f] = 1;
    body.mean_error[f] = fit.rms;
  }
  return body;
}

}  // namespace ft
