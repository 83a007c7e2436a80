#include "fingertrack/train/dataset.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

#include "fingertrack/core/topology.h"

namespace ft::train {

namespace {
struct Columns {
  int body = -1;
  std::array<int, kJoints> joint{};
};

// The marker labelled as each joint (-1: none).
std::array<int, kJoints> joint_columns(const Take& t) {
  std::array<int, kJoints> joint;
  joint.fill(-1);
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (t.markers[i].labelled)
      if (auto j = joint_from_label(t.markers[i].name)) joint[*j] = static_cast<int>(i);
  return joint;
}

Columns find_columns(const TakeSource& s, bool need_joints) {
  Columns c;
  c.body = static_cast<int>(s.take.rigid_body_index(s.body));
  c.joint = joint_columns(s.take);
  for (int j = 0; j < kJoints; ++j)
    if ((need_joints || joint_level(j) == kTipLevel) && c.joint[j] < 0)
      throw std::invalid_argument(s.take.source + ": no labelled marker " + joint_name(j) +
                                  " (label the take first: fingertrack label)");
  return c;
}

Pose world_T_hand(const TakeSource& s, const RigidBodyTrack& b, size_t f) { return b.world_T_body[f] * s.hand_T_body.inverse(); }

// Calls fn(frame) for each frame of s whose rigid body is tracked and that is not left out.
template <class F>
void for_each_usable_frame(const TakeSource& s, const RigidBodyTrack& b, F&& fn) {
  auto skip = s.left_out.begin();
  for (size_t f = 0; f < s.take.frames; ++f) {
    if (!b.valid[f]) continue;
    while (skip != s.left_out.end() && *skip < f) ++skip;
    if (skip != s.left_out.end() && *skip == f) continue;
    fn(f);
  }
}

Quat small_rotation(std::mt19937_64& rng, double sd) {
  std::normal_distribution<double> n(0, 1);
  const Vec3 v(n(rng) * sd, n(rng) * sd, n(rng) * sd);
  const double a = v.norm();
  return a < 1e-15 ? Quat::Identity() : Quat(Eigen::AngleAxisd(a, v / a));
}
}  // namespace

std::optional<Side> named_side(const Take& take) {
  if (const auto it = take.meta.find("hand_side"); it != take.meta.end())
    if (const auto s = side_from_name(it->second)) return s;
  for (const auto& m : take.markers) {
    const auto pos = m.name.rfind(':');
    const std::string prefix = pos == std::string::npos ? "" : m.name.substr(0, pos);
    if (iequals(prefix, "LeftHand") || iequals(prefix, "Left") || iequals(prefix, "L")) return Side::Left;
  }
  return std::nullopt;
}

Augment simulated_hands_augment() {
  Augment a;
  a.tip_noise = 0.0002;
  a.body_jitter_m = 0.0003;
  a.body_jitter_rad = 0.004;
  a.mount_m = 0.002;
  a.mount_rad = 0.02;
  a.scale_error = 0.03;
  return a;
}

Take joint_centres_of(const Take& points) {
  Take c;
  c.frames = points.frames;
  c.rate = points.rate;
  for (const auto& m : points.markers)
    if (m.name.rfind("JC_", 0) == 0) c.markers.push_back(m);
  return c;
}

TakeSource make_source(Take take, std::optional<Side> side) {
  TakeSource s;
  s.side = side ? *side : named_side(take).value_or(Side::Right);
  // Who it is, only when the take says so: a take per person would count persons that are not.
  const auto p = take.meta.find("person");
  s.person = p != take.meta.end() ? p->second : "";
  s.take = std::move(take);
  return s;
}

double take_hand_scale(const TakeSource& s) {
  const Columns c = find_columns(s, false);
  const auto& b = s.take.rigid_bodies[c.body];
  std::vector<double> radii;
  for (size_t f = 0; f < s.take.frames; ++f) {
    if (!b.valid[f]) continue;
    const Pose h = world_T_hand(s, b, f).inverse();
    double r = 0;
    bool all = true;
    for (int fi = 0; fi < kFingers; ++fi) {
      const Vec3& p = s.take.markers[c.joint[joint_index(fi, kTipLevel)]].p[f];
      if (!finite(p)) all = false;
      else r = std::max(r, (h * p).norm());
    }
    if (all) radii.push_back(r);
  }
  const double scale = hand_scale_from_radii(radii);
  if (!std::isfinite(scale)) throw std::invalid_argument(s.take.source + ": no frame shows the rigid body and five fingertips");
  return scale;
}

PoseSamples PoseSamples::subset(const std::vector<size_t>& idx) const {
  PoseSamples o;
  o.persons = persons;
  for (size_t i : idx) {
    o.tips.push_back(tips[i]);
    o.joints.push_back(joints[i]);
    o.scale.push_back(scale[i]);
    o.take.push_back(take[i]);
    o.person.push_back(person[i]);
    o.frame.push_back(frame[i]);
    if (has_centres()) o.centres.push_back(centres[i]);
  }
  return o;
}

PoseSamples collect_samples(const std::vector<TakeSource>& sources) {
  PoseSamples out;
  std::map<std::string, int> person_ids;
  const auto& pj = predicted_joints();
  // Centres only when every source knows them (the networks learn from all samples or none).
  bool centres = !sources.empty();
  for (const auto& s : sources) centres = centres && !s.centres.markers.empty();
  for (size_t t = 0; t < sources.size(); ++t) {
    const auto& s = sources[t];
    const Columns c = find_columns(s, true);
    std::array<int, kJoints> jc{};
    if (centres) {
      if (s.centres.frames != s.take.frames)
        throw std::invalid_argument(s.take.source + ": its joint centres have " + std::to_string(s.centres.frames) + " frames, the take " + std::to_string(s.take.frames));
      for (int j = 0; j < kJoints; ++j) {
        const auto m = s.centres.find_marker("JC_" + joint_name(j));
        if (!m) throw std::invalid_argument(s.take.source + ": its joint centres lack JC_" + joint_name(j));
        jc[j] = static_cast<int>(*m);
      }
    }
    const double scale = s.scale > 0 ? s.scale : take_hand_scale(s);
    auto [it, added] = person_ids.emplace(s.person, static_cast<int>(out.persons.size()));
    if (added) out.persons.push_back(s.person);
    const auto& b = s.take.rigid_bodies[c.body];
    for_each_usable_frame(s, b, [&](size_t f) {
      bool all = true;
      for (int j = 0; j < kJoints && all; ++j) all = finite(s.take.markers[c.joint[j]].p[f]) && (!centres || finite(s.centres.markers[jc[j]].p[f]));
      if (!all) return;
      const Pose h = world_T_hand(s, b, f).inverse();
      std::array<Vec3, kTips> tips;
      std::array<Vec3, kPredicted> joints;
      for (int fi = 0; fi < kFingers; ++fi) tips[fi] = to_right_hand(h * s.take.markers[c.joint[joint_index(fi, kTipLevel)]].p[f], s.side);
      for (int k = 0; k < kPredicted; ++k) joints[k] = to_right_hand(h * s.take.markers[c.joint[pj[k]]].p[f], s.side);
      out.tips.push_back(tips);
      out.joints.push_back(joints);
      if (centres) {
        std::array<Vec3, kJoints> cs;
        for (int j = 0; j < kJoints; ++j) cs[j] = to_right_hand(h * s.centres.markers[jc[j]].p[f], s.side);
        out.centres.push_back(cs);
      }
      out.scale.push_back(static_cast<float>(scale));
      out.take.push_back(static_cast<int>(t));
      out.person.push_back(it->second);
      out.frame.push_back(f);
    });
  }
  return out;
}

TipSamples collect_tip_samples(const std::vector<TakeSource>& sources) {
  TipSamples out;
  for (size_t t = 0; t < sources.size(); ++t) {
    const auto& s = sources[t];
    const Columns c = find_columns(s, false);
    const double scale = s.scale > 0 ? s.scale : take_hand_scale(s);
    const auto& b = s.take.rigid_bodies[c.body];
    for_each_usable_frame(s, b, [&](size_t f) {
      const Pose h = world_T_hand(s, b, f).inverse();
      std::array<Vec3, kTips> tips;
      bool all = true;
      for (int fi = 0; fi < kFingers && all; ++fi) {
        const Vec3& p = s.take.markers[c.joint[joint_index(fi, kTipLevel)]].p[f];
        all = finite(p);
        tips[fi] = to_right_hand(h * p, s.side);
      }
      if (!all) return;
      out.tips.push_back(tips);
      out.scale.push_back(static_cast<float>(scale));
      out.take.push_back(static_cast<int>(t));
      out.frame.push_back(f);
    });
  }
  return out;
}

bool has_all_joints(const Take& take) {
  const auto joint = joint_columns(take);
  return std::all_of(joint.begin(), joint.end(), [](int i) { return i >= 0; });
}

Split parse_split(const std::string& s) {
  if (s == "frames" || s == "random") return Split::RandomFrames;
  if (s == "take") return Split::ByTake;
  if (s == "hand" || s == "person") return Split::ByHand;
  throw std::invalid_argument("unknown split '" + s + "' (frames, take, hand)");
}

void split_samples(const PoseSamples& s, Split how, double frac, uint64_t seed, std::vector<size_t>& train,
                   std::vector<size_t>& test) {
  train.clear();
  test.clear();
  if (how == Split::RandomFrames) {
    std::vector<size_t> idx(s.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::mt19937_64 rng(seed);
    std::shuffle(idx.begin(), idx.end(), rng);
    const size_t nt = static_cast<size_t>(frac * idx.size() + 0.5);
    test.assign(idx.begin(), idx.begin() + static_cast<long>(nt));
    train.assign(idx.begin() + static_cast<long>(nt), idx.end());
  } else {
    if (how == Split::ByHand)
      for (size_t i = 0; i < s.size(); ++i)
        if (s.persons[static_cast<size_t>(s.person[i])].empty())
          throw std::invalid_argument("a split by hand needs takes that say who they are: some do not ('person' in the file, or train --persons A,B,...); or split by take");
    const auto& key = how == Split::ByTake ? s.take : s.person;
    const int groups = key.empty() ? 0 : *std::max_element(key.begin(), key.end()) + 1;
    if (groups < 2) throw std::invalid_argument(std::string("a split by ") + (how == Split::ByTake ? "take" : "hand") +
                                                " needs at least two " + (how == Split::ByTake ? "takes" : "persons"));
    const int held = std::clamp(static_cast<int>(frac * groups + 0.5), 1, groups - 1);
    for (size_t i = 0; i < s.size(); ++i) (key[i] >= groups - held ? test : train).push_back(i);
  }
}

namespace {
// Features of the tips, and targets (the points over the scale): the 15 joints, or the 20 centres.
template <size_t N>
void fill(const std::array<Vec3, kTips>& tips, const std::array<Vec3, N>& points, double scale, float* x, float* y) {
  for (int k = 0; k < kTips; ++k) marker_to_features(tips[k], scale, x + 3 * k);
  if (y)
    for (size_t k = 0; k < N; ++k)
      for (int a = 0; a < 3; ++a) y[3 * k + a] = static_cast<float>(points[k][a] / scale);
}
}  // namespace

void pose_matrices(const PoseSamples& s, Eigen::MatrixXf& x, Eigen::MatrixXf& y) {
  x.resize(kFeatures, static_cast<long>(s.size()));
  y.resize(kTargets, static_cast<long>(s.size()));
  for (size_t i = 0; i < s.size(); ++i) fill(s.tips[i], s.joints[i], s.scale[i], x.col(static_cast<long>(i)).data(), y.col(static_cast<long>(i)).data());
}

void centre_matrices(const PoseSamples& s, Eigen::MatrixXf& x, Eigen::MatrixXf& y) {
  if (!s.has_centres()) throw std::invalid_argument("the samples carry no joint centres");
  x.resize(kFeatures, static_cast<long>(s.size()));
  y.resize(3 * kJoints, static_cast<long>(s.size()));
  for (size_t i = 0; i < s.size(); ++i) fill(s.tips[i], s.centres[i], s.scale[i], x.col(static_cast<long>(i)).data(), y.col(static_cast<long>(i)).data());
}

namespace {
// One augmented draw of a sample: the same rigid error moves tips and joints (a hand frame that is
// off by a little), noise moves the tips only, and the scale estimate is off by a factor.
template <size_t N>
void augment_one(const Augment& a, std::mt19937_64& rng, std::array<Vec3, kTips>& tips, std::array<Vec3, N>& joints, double& scale) {
  std::normal_distribution<double> n(0, 1);
  if (a.mount_m > 0 || a.mount_rad > 0 || a.body_jitter_m > 0 || a.body_jitter_rad > 0) {
    const Quat q = small_rotation(rng, std::hypot(a.mount_rad, a.body_jitter_rad));
    const double tsd = std::hypot(a.mount_m, a.body_jitter_m);
    const Vec3 t(n(rng) * tsd, n(rng) * tsd, n(rng) * tsd);
    for (auto& p : tips) p = q * p + t;
    for (auto& p : joints) p = q * p + t;
  }
  if (a.tip_noise > 0)
    for (auto& p : tips) p += a.tip_noise * Vec3(n(rng), n(rng), n(rng));
  if (a.scale_error > 0) scale *= std::exp(a.scale_error * n(rng));
}
}  // namespace

namespace {
// Augmented copies of the samples with the targets of one kind (joints or centres), one column each.
template <class Targets>
void augmented_matrices(const PoseSamples& s, const std::vector<Targets>& targets, long rows, const Augment& a, std::mt19937_64& rng,
                        Eigen::MatrixXf& x, Eigen::MatrixXf& y) {
  x.resize(kFeatures, static_cast<long>(s.size()));
  y.resize(rows, static_cast<long>(s.size()));
  for (size_t i = 0; i < s.size(); ++i) {
    auto tips = s.tips[i];
    auto t = targets[i];
    double scale = s.scale[i];
    augment_one(a, rng, tips, t, scale);
    fill(tips, t, scale, x.col(static_cast<long>(i)).data(), y.col(static_cast<long>(i)).data());
  }
}
}  // namespace

void pose_matrices_augmented(const PoseSamples& s, const Augment& a, std::mt19937_64& rng, Eigen::MatrixXf& x,
                             Eigen::MatrixXf& y) {
  augmented_matrices(s, s.joints, kTargets, a, rng, x, y);
}

void centre_matrices_augmented(const PoseSamples& s, const Augment& a, std::mt19937_64& rng, Eigen::MatrixXf& x, Eigen::MatrixXf& y) {
  if (!s.has_centres()) throw std::invalid_argument("the samples carry no joint centres");
  augmented_matrices(s, s.centres, 3 * kJoints, a, rng, x, y);
}

void labeller_matrices(const PoseSamples& s, std::mt19937_64& rng, Eigen::MatrixXf& x, Eigen::MatrixXf& y_codes,
                       Eigen::MatrixXf& y_class, const Augment* a) {
  const long n = static_cast<long>(s.size());
  x.resize(kFeatures, n);
  y_codes.resize(kTips, n);
  y_class.resize(kTips, n);
  std::array<int, kTips> perm{0, 1, 2, 3, 4};
  for (long i = 0; i < n; ++i) {
    auto tips = s.tips[static_cast<size_t>(i)];
    double scale = s.scale[static_cast<size_t>(i)];
    if (a && a->any()) {
      auto joints = s.joints[static_cast<size_t>(i)];
      augment_one(*a, rng, tips, joints, scale);
    }
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int slot = 0; slot < kTips; ++slot) {
      marker_to_features(tips[perm[slot]], scale, x.col(i).data() + 3 * slot);
      y_codes(slot, i) = kFingerCodes[perm[slot]];
      y_class(slot, i) = static_cast<float>(perm[slot]);
    }
  }
}

std::vector<double> pose_errors(const PoseSamples& s, const Eigen::MatrixXf& pred, Eigen::MatrixXf* per_joint) {
  std::vector<double> e(s.size());
  if (per_joint) per_joint->resize(kPredicted, static_cast<long>(s.size()));
  for (size_t i = 0; i < s.size(); ++i) {
    double sum = 0;
    for (int k = 0; k < kPredicted; ++k) {
      const Vec3 p = pred.block<3, 1>(3 * k, static_cast<long>(i)).cast<double>() * s.scale[i];
      const double d = (p - s.joints[i][k]).norm();
      if (per_joint) (*per_joint)(k, static_cast<long>(i)) = static_cast<float>(d);
      sum += d;
    }
    e[i] = sum;
  }
  return e;
}

}  // namespace ft::train
