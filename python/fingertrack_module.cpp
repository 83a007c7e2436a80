// The Python module `fingertrack` over the real-time tracker (pybind11, numpy arrays in and
// out). Frames in the world of the take or of Motive: metres, quaternions x, y, z, w (converted
// to Eigen's w-first order here, at the boundary). A Tracker gives frame by frame exactly what
// `serve` and `solve --online` give for the same model, side, scale and calibration.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/joint_frames.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/runtime/fit_frame.h"
#include "fingertrack/sim/motion_fit.h"


namespace py = pybind11;
using namespace ft;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// One frame's result, as numpy arrays (copies: a result outlives the next frame).
struct Result {
  py::array_t<double> joints, centres;
  py::array_t<int> marker_of_finger;
  py::array_t<float> confidence;
  py::array_t<uint32_t> finger_flags;
  uint32_t flags = 0;
  bool has_centres = false;
};

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

void need_shape(const py::array& a, std::initializer_list<py::ssize_t> shape, const char* what) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  size_t i = 0;
  for (py::ssize_t n : shape) {
    ok = ok && (n < 0 || a.shape(static_cast<py::ssize_t>(i)) == n);
    ++i;
  }
  if (!ok) throw py::value_error(std::string(what) + " has shape " + shape_of(a) + ", expected " + [&] {
                                   std::string s = "(";
                                   size_t k = 0;
                                   for (py::ssize_t n : shape) s += (k++ ? ", " : "") + (n < 0 ? std::string("N") : std::to_string(n));
                                   return s + (shape.size() == 1 ? ",)" : ")");
                                 }());
}

// Position and quaternion x, y, z, w -> Eigen's w-first order, normalised where it can be.
Pose pose_xyzw(double px, double py, double pz, double qx, double qy, double qz, double qw) {
  Pose t;
  t.t = Vec3(px, py, pz);
  t.q = Eigen::Quaterniond(qw, qx, qy, qz);
  if (const double n = t.q.norm(); std::isfinite(n) && n > 0) t.q.normalize();
  return t;
}

Pose pose_from(const Array& pos, const Array& quat_xyzw) {
  need_shape(pos, {3}, "body_pos");
  need_shape(quat_xyzw, {4}, "body_quat_xyzw");
  const double* p = pos.data();
  const double* q = quat_xyzw.data();
  return pose_xyzw(p[0], p[1], p[2], q[0], q[1], q[2], q[3]);
}

// The arrays of a solved take, filled frame by frame: what both solve modes return.
class SolvedArrays {
 public:
  explicit SolvedArrays(py::ssize_t nf)
      : joints_({nf, py::ssize_t{20}, py::ssize_t{3}}), centres_({nf, py::ssize_t{20}, py::ssize_t{3}}), mof_({nf, py::ssize_t{5}}),
        conf_({nf, py::ssize_t{5}}), flags_(nf) {}
  /// Frame f; column(k): the markers-array column of the frame's k-th cloud marker.
  template <class Column>
  void put(py::ssize_t f, const FrameOutput& out, const Column& column) {
    auto J = joints_.mutable_unchecked<3>();
    auto C = centres_.mutable_unchecked<3>();
    auto M = mof_.mutable_unchecked<2>();
    auto K = conf_.mutable_unchecked<2>();
    for (int j = 0; j < 20; ++j)
      for (int a = 0; a < 3; ++a) J(f, j, a) = out.joints[j][a], C(f, j, a) = out.has_centres ? out.centres[j][a] : NAN;
    // Marker columns of the input array (not of the frame's cloud), -1 where held.
    for (int k = 0; k < 5; ++k) M(f, k) = out.marker_of_finger[k] >= 0 ? column(static_cast<size_t>(out.marker_of_finger[k])) : -1, K(f, k) = out.confidence[k];
    flags_.mutable_at(f) = out.flags;
    has_centres_ = out.has_centres;
  }
  py::dict dict() const {
    py::dict d;
    d["joints"] = joints_;
    d["centres"] = has_centres_ ? py::object(centres_) : py::none();
    d["marker_of_finger"] = mof_;
    d["confidence"] = conf_;
    d["flags"] = flags_;
    return d;
  }

 private:
  py::array_t<double> joints_, centres_;
  py::array_t<int> mof_;
  py::array_t<float> conf_;
  py::array_t<uint32_t> flags_;
  bool has_centres_ = false;
};

// The arrays of a take as solve takes them: their shapes checked against the markers' frames.
py::ssize_t check_take_arrays(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, const Array& times,
                              const std::optional<py::array_t<bool>>& valid) {
  need_shape(markers, {-1, -1, 3}, "markers");
  const py::ssize_t nf = markers.shape(0);
  need_shape(body_pos, {nf, 3}, "body_pos");
  need_shape(body_quat_xyzw, {nf, 4}, "body_quat_xyzw");
  need_shape(times, {nf}, "times");
  if (valid) need_shape(*valid, {nf}, "body_valid");
  return nf;
}

// A take of the arrays solve takes (one marker track per column, the body as "Hand"); its rate
// from the times, which must be evenly spaced (`what`: the caller, for the error).
std::pair<Take, RigidBodyTrack> take_from_arrays(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, const Array& times,
                                                 const std::optional<py::array_t<bool>>& valid, const std::string& what) {
  const py::ssize_t nf = check_take_arrays(markers, body_pos, body_quat_xyzw, times, valid), nm = markers.shape(1);
  const auto tm = times.unchecked<1>();
  Take take;
  take.frames = static_cast<size_t>(nf);
  take.start_time = nf > 0 ? tm(0) : 0;
  take.rate = 240;
  if (nf > 1) {
    std::vector<double> dt(static_cast<size_t>(nf - 1));
    for (py::ssize_t f = 1; f < nf; ++f) dt[static_cast<size_t>(f - 1)] = tm(f) - tm(f - 1);
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    const double step = dt[dt.size() / 2];  // the median step: one late frame is named, not the first
    if (!(step > 0) || !std::isfinite(step)) throw py::value_error("times must increase (a take's frame times)");
    for (py::ssize_t f = 1; f < nf; ++f)
      if (std::abs(tm(f) - tm(f - 1) - step) > 0.01 * step)
        throw py::value_error("times are not evenly spaced at frame " + std::to_string(f) + " (step " + std::to_string(tm(f) - tm(f - 1)) +
                              " s against " + std::to_string(step) + " s): " + what + " needs a take's frame rate");
    take.rate = 1 / step;
    if (const double r = std::round(take.rate); std::abs(take.rate - r) < 1e-6 * r) take.rate = r;  // 240, not 239.99999997
  }
  const auto mk = markers.unchecked<3>();
  for (py::ssize_t i = 0; i < nm; ++i) {
    MarkerTrack m{"m" + std::to_string(i), false, TrackPoints(take.frames)};
    for (py::ssize_t f = 0; f < nf; ++f)
      if (const Vec3 p(mk(f, i, 0), mk(f, i, 1), mk(f, i, 2)); finite(p)) m.p.set(static_cast<size_t>(f), p);
    take.markers.push_back(std::move(m));
  }
  RigidBodyTrack body;
  body.name = "Hand";
  const auto bp = body_pos.unchecked<2>();
  const auto bq = body_quat_xyzw.unchecked<2>();
  for (py::ssize_t f = 0; f < nf; ++f) {
    body.world_T_body.push_back(pose_xyzw(bp(f, 0), bp(f, 1), bp(f, 2), bq(f, 0), bq(f, 1), bq(f, 2), bq(f, 3)));
    body.valid.push_back(valid ? valid->at(f) : 1);
  }
  return {std::move(take), std::move(body)};
}

class PyTracker {
 public:
  PyTracker(const std::optional<std::string>& model, const std::string& side, double scale, const std::optional<std::string>& calibration,
            bool smooth, const std::string& kinematic_fit, int labeller_orders) {
    if (kinematic_fit != "auto" && kinematic_fit != "on" && kinematic_fit != "off")
      throw py::value_error("kinematic_fit must be 'auto', 'on' or 'off', not '" + kinematic_fit + "'");
    const auto hand = side_from_name(side);
    if (!hand || (side != "right" && side != "left")) throw py::value_error("side must be 'right' or 'left', not '" + side + "'");
    const std::string dir = model ? *model : default_model_dir();
    bundle_ = read_bundle(dir);
    TrackerConfig cfg;
    cfg.side = *hand;
    cfg.smoothing = smooth;
    cfg.labeller_orders = labeller_orders;  // the Tracker refuses any but 1 and 5 (ValueError)
    std::string calib = calibration ? *calibration : "";
    if (calib.empty() && std::filesystem::exists(dir + "/calibration.json")) calib = dir + "/calibration.json";
    if (!calib.empty()) {
      const CalibrationFile c = read_calibration(calib);
      if (c.side && *c.side != *hand)
        throw py::value_error(calib + ": calibrated on a " + std::string(side_name(*c.side)) + " hand, not a " + side + " one");
      cfg.hand_T_body = c.hand_T_body;
      cfg.scale = c.scale;
    }
    if (scale > 0) cfg.scale = scale;
    if (!std::isfinite(scale) || scale < 0) throw py::value_error("scale must be a positive number of metres, or 0 to estimate it");
    tracker_ = std::make_unique<Tracker>(bundle_, cfg);
    side_ = side;
    // An adapted model's hand, by solve's and serve's rule (it lives in the frame of the model's
    // own calibration.json); std::invalid_argument comes out as ValueError.
    hand_ = sim::adapted_hand(dir, kinematic_fit, calib, *hand, {"kinematic_fit", "the tracker uses", "the tracker is for a", ""});
    if (hand_) fit_.emplace(*hand_);
  }

  Result process(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, double time_s, bool body_valid) {
    if (markers.ndim() == 2 && markers.shape(0) == 0) {
      buf_.clear();
    } else {
      need_shape(markers, {-1, 3}, "markers");
      const double* m = markers.data();
      buf_.assign(static_cast<size_t>(markers.shape(0) * 3), 0.f);
      for (size_t i = 0; i < buf_.size(); ++i) buf_[i] = static_cast<float>(m[i]);
    }
    FrameInput in{time_s, body_valid, pose_from(body_pos, body_quat_xyzw), buf_.data(), static_cast<int>(buf_.size() / 3)};
    FrameOutput out;
    tracker_->process(in, out);
    if (fit_) refine(*fit_, in, last_body_, out);
    return to_result(out);
  }

  /// Every frame of a take at once (online labels, as process() frame by frame): markers
  /// (F, M, 3) with NaN where a marker is not seen, the body (F, 3), (F, 4), times (F,) and
  /// optionally which frames have the body (F,).
  py::dict solve(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, const Array& times, std::optional<py::array_t<bool>> valid,
                 const std::string& labels) {
    if (labels == "whole_take") return solve_whole_take(markers, body_pos, body_quat_xyzw, times, valid);
    if (labels != "online") throw py::value_error("labels must be 'online' or 'whole_take', not '" + labels + "'");
    const py::ssize_t nf = check_take_arrays(markers, body_pos, body_quat_xyzw, times, valid), nm = markers.shape(1);
    SolvedArrays r(nf);
    const auto mk = markers.unchecked<3>();
    const auto bp = body_pos.unchecked<2>();
    const auto bq = body_quat_xyzw.unchecked<2>();
    const auto tm = times.unchecked<1>();
    std::vector<int> index;  // the marker column of each cloud entry
    FrameOutput out;
    for (py::ssize_t f = 0; f < nf; ++f) {
      buf_.clear();
      index.clear();
      for (py::ssize_t i = 0; i < nm; ++i) {
        const double x = mk(f, i, 0), y = mk(f, i, 1), z = mk(f, i, 2);
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
        buf_.insert(buf_.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
        index.push_back(static_cast<int>(i));
      }
      const Pose p = pose_xyzw(bp(f, 0), bp(f, 1), bp(f, 2), bq(f, 0), bq(f, 1), bq(f, 2), bq(f, 3));
      const bool ok = valid ? valid->at(f) : true;
      FrameInput in{tm(f), ok, p, buf_.data(), static_cast<int>(buf_.size() / 3)};
      tracker_->process(in, out);
      if (fit_) refine(*fit_, in, last_body_, out);
      r.put(f, out, [&](size_t k) { return index[k]; });
    }
    return r.dict();
  }

  /// The same arrays solved as `fingertrack solve` does by default: the labels the whole take
  /// supports best (solve.h), on fresh trackers (this one's state is neither used nor changed).
  /// Times must be evenly spaced (a take's frame rate).
  py::dict solve_whole_take(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, const Array& times,
                            std::optional<py::array_t<bool>> valid) {
    const auto [take, body] = take_from_arrays(markers, body_pos, body_quat_xyzw, times, valid, "labels='whole_take'");
    const auto nf = static_cast<py::ssize_t>(take.frames);
    SolvedArrays r(nf);
    SolveOptions opt;
    opt.tracker = tracker_->config();
    std::optional<sim::KinematicFit> fit;  // fresh, as the trackers
    if (hand_) fit.emplace(*hand_);
    Pose last;
    FrameOutput fitted;
    solve_take(take, body, tracker_->model(), opt, [&](const SolvedFrame& s) {
      const FrameOutput* o = &s.output;
      if (fit) {
        fitted = s.output;
        refine(*fit, s.input, last, fitted);
        o = &fitted;
      }
      // The take's tracks are the columns of the markers array.
      r.put(static_cast<py::ssize_t>(s.frame), *o, [&](size_t k) { return static_cast<int>(s.track_of_marker[k]); });
    });
    return r.dict();
  }

  /// The rigid body's mounting fitted from the take's motion (as `fingertrack calibrate
  /// --from-motion`): the simulator's hand fitted to the tips with the mounting free, within
  /// about 20 degrees and 20 mm of this tracker's frame (its calibration's, else the rigid
  /// body's), the cloud's tips labelled by solve with this tracker's model and side. Writes
  /// calibration.json to `output` if given.
  py::dict calibrate_from_motion(const Array& markers, const Array& body_pos, const Array& body_quat_xyzw, const Array& times,
                                 std::optional<py::array_t<bool>> valid, double marker_diameter_mm, const std::optional<std::string>& output) {
    if (!(marker_diameter_mm > 0) || !std::isfinite(marker_diameter_mm))
      throw py::value_error("marker_diameter_mm must be a positive number of millimetres, not " + std::to_string(marker_diameter_mm));
    const auto [take, body] = take_from_arrays(markers, body_pos, body_quat_xyzw, times, valid, "calibrate_from_motion");
    const TrackerConfig& cfg = tracker_->config();
    const sim::MotionCalibration mc = sim::calibrate_from_motion(take, body, tracker_->model(), cfg, marker_diameter_mm / 1000);
    const Pose& hb = mc.hand_T_body;
    const double scale = mc.scale_or(bundle_.default_scale);  // as write_motion_calibration writes it
    const Quat turn = hb.q * cfg.hand_T_body.q.inverse();
    py::dict d;
    d["hand_T_body_q_xyzw"] = py::make_tuple(hb.q.x(), hb.q.y(), hb.q.z(), hb.q.w());
    d["hand_T_body_t"] = py::make_tuple(hb.t.x(), hb.t.y(), hb.t.z());
    d["scale_m"] = scale;
    d["side"] = side_;
    d["frames"] = mc.fit.frames_used;
    d["tip_frames"] = mc.tip_frames;
    d["tips_from"] = mc.how;
    d["fit_rms_m"] = mc.fit.rms_m;
    d["hand_length_m"] = mc.fit.hand.hand_length;
    d["mount_rotation_sd_rad"] = mc.rotation_sd_rad;
    d["mount_translation_sd_m"] = mc.translation_sd_m;
    d["turned_deg"] = Eigen::AngleAxisd(turn).angle() * 180 / M_PI;  // from the frame it started in
    d["moved_m"] = (hb.t - cfg.hand_T_body.t).norm();
    d["outside_the_population"] = mc.outside;
    if (output)
      sim::write_motion_calibration(*output, mc, cfg.side, bundle_.default_scale, marker_diameter_mm / 1000,
                                    {{"source", "the Python module's Tracker.calibrate_from_motion"}});
    return d;
  }

  void reset() {
    tracker_->reset();
    if (fit_) fit_->reset();
  }
  bool kinematic_fit() const { return fit_.has_value(); }
  const std::string& side() const { return side_; }
  double scale() const { return tracker_->config().scale; }

 private:
  // The frame's joints onto the person's hand, as solve and serve do (a frame the tracker did
  // not solve starts the fit afresh); last_body: the last valid rigid body, kept here.
  void refine(sim::KinematicFit& fit, const FrameInput& in, Pose& last_body, FrameOutput& out) const {
    if (in.body_valid) last_body = in.world_T_body;
    fit_frame(fit, last_body * tracker_->config().hand_T_body.inverse(), out);
  }

  Result to_result(const FrameOutput& out) const {
    Result r;
    r.joints = py::array_t<double>({py::ssize_t{20}, py::ssize_t{3}});
    auto J = r.joints.mutable_unchecked<2>();
    for (int j = 0; j < 20; ++j)
      for (int a = 0; a < 3; ++a) J(j, a) = out.joints[j][a];
    r.has_centres = out.has_centres;
    r.centres = py::array_t<double>({py::ssize_t{20}, py::ssize_t{3}});
    auto C = r.centres.mutable_unchecked<2>();
    for (int j = 0; j < 20; ++j)
      for (int a = 0; a < 3; ++a) C(j, a) = out.has_centres ? out.centres[j][a] : NAN;
    r.marker_of_finger = py::array_t<int>(5);
    r.confidence = py::array_t<float>(5);
    r.finger_flags = py::array_t<uint32_t>(5);
    for (int k = 0; k < 5; ++k) {
      r.marker_of_finger.mutable_at(k) = out.marker_of_finger[k];
      r.confidence.mutable_at(k) = out.confidence[k];
      r.finger_flags.mutable_at(k) = out.finger_flags[k];
    }
    r.flags = out.flags;
    return r;
  }

  ModelBundle bundle_;
  std::unique_ptr<Tracker> tracker_;
  std::optional<sim::HandParams> hand_;    // an adapted model's, when its kinematic fit is on
  std::optional<sim::KinematicFit> fit_;
  Pose last_body_;
  std::vector<float> buf_;
  std::string side_;
};

// A take as numpy arrays: markers (F, M, 3) in metres with NaN where unseen.
py::dict read_take_py(const std::string& path, const std::string& rigid_body) {
  ReadOptions o;
  o.rigid_body_name = rigid_body;
  const Take t = read_take(path, o);
  const auto nf = static_cast<py::ssize_t>(t.frames), nm = static_cast<py::ssize_t>(t.markers.size());
  py::array_t<double> markers({nf, nm, py::ssize_t{3}});
  auto M = markers.mutable_unchecked<3>();
  py::list names;
  py::array_t<bool> labelled(nm);
  for (py::ssize_t i = 0; i < nm; ++i) {
    const auto& m = t.markers[static_cast<size_t>(i)];
    names.append(m.name);
    labelled.mutable_at(i) = m.labelled;
    for (py::ssize_t f = 0; f < nf; ++f)
      for (int a = 0; a < 3; ++a) M(f, i, a) = m.p[static_cast<size_t>(f)][a];
  }
  py::dict bodies;
  for (const auto& b : t.rigid_bodies) {
    py::array_t<double> pos({nf, py::ssize_t{3}}), quat({nf, py::ssize_t{4}}), err(nf);
    py::array_t<bool> valid(nf);
    auto P = pos.mutable_unchecked<2>();
    auto Q = quat.mutable_unchecked<2>();
    for (py::ssize_t f = 0; f < nf; ++f) {
      const Pose& p = b.world_T_body[static_cast<size_t>(f)];
      for (int a = 0; a < 3; ++a) P(f, a) = p.t[a];
      Q(f, 0) = p.q.x(), Q(f, 1) = p.q.y(), Q(f, 2) = p.q.z(), Q(f, 3) = p.q.w();
      valid.mutable_at(f) = b.valid[static_cast<size_t>(f)] != 0;
      err.mutable_at(f) = static_cast<size_t>(f) < b.mean_error.size() ? b.mean_error[static_cast<size_t>(f)] : NAN;
    }
    py::dict d;
    d["pos"] = pos;
    d["quat_xyzw"] = quat;
    d["valid"] = valid;
    d["mean_error"] = err;
    bodies[py::str(b.name)] = d;
  }
  py::array_t<double> times(nf);
  for (py::ssize_t f = 0; f < nf; ++f) times.mutable_at(f) = t.start_time + static_cast<double>(f) / t.rate;
  py::dict meta;
  for (const auto& [k, v] : t.meta) meta[py::str(k)] = v;
  py::dict d;
  d["rate"] = t.rate;
  d["frames"] = t.frames;
  d["times"] = times;
  d["names"] = names;
  d["labelled"] = labelled;
  d["markers"] = markers;
  d["rigid_bodies"] = bodies;
  d["format"] = t.format;
  d["meta"] = meta;
  return d;
}

}  // namespace

PYBIND11_MODULE(fingertrack, m) {
  m.doc() = "fingertrack: all fingers of a hand from five fingertip markers and a rigid body (the real-time tracker, in Python)";
  py::list joints, flags;
  for (int j = 0; j < kJoints; ++j) joints.append(joint_name(j));
  for (int b = 0; b < kTrackerFlags; ++b) flags.append(tracker_flag_name(b));
  m.attr("JOINT_NAMES") = py::tuple(joints);
  m.attr("FLAG_NAMES") = py::tuple(flags);
  m.attr("__version__") = "0.1.0";
  m.def("default_model_dir", &default_model_dir, "The shipped default model's directory ($FINGERTRACK_MODEL overrides).");
  m.def("installed_data_dir", &installed_data_dir, "PREFIX/share/fingertrack of an installed copy, or '' in a build tree.");

  py::class_<Result>(m, "Frame", "One frame's result: joints (20, 3) world metres in JOINT_NAMES order, ...")
      .def_readonly("joints", &Result::joints, "(20, 3) skin markers, world metres, rows in JOINT_NAMES order")
      .def_property_readonly(
          "centres", [](const Result& r) -> py::object { return r.has_centres ? py::object(r.centres) : py::none(); },
          "(20, 3) joint centres (what drives a skeleton), or None when the model has none")
      .def_readonly("marker_of_finger", &Result::marker_of_finger, "(5,) the row of the markers given per finger (thumb..little), -1 where held")
      .def_readonly("confidence", &Result::confidence, "(5,) per finger, 0..1")
      .def_readonly("finger_flags", &Result::finger_flags, "(5,) flag bits per finger")
      .def_readonly("flags", &Result::flags, "flag bits of the frame (bit b is FLAG_NAMES[b])")
      .def_property_readonly(
          "flag_names", [](const Result& r) {
            py::list l;
            for (int b = 0; b < kTrackerFlags; ++b)
              if (r.flags & (1u << b)) l.append(tracker_flag_name(b));
            return l;
          },
          "the names of the frame's flags");

  py::class_<PyTracker>(m, "Tracker", "The real-time tracker of one hand: unlabelled markers and the rigid body in, 20 joints out.")
      .def(py::init<const std::optional<std::string>&, const std::string&, double, const std::optional<std::string>&, bool, const std::string&, int>(),
           py::arg("model") = py::none(), py::arg("side") = "right", py::arg("scale") = 0.0, py::arg("calibration") = py::none(), py::arg("smooth") = false,
           py::arg("kinematic_fit") = "auto", py::arg("labeller_orders") = TrackerConfig{}.labeller_orders,
           "model: a model directory (None: the default model); side: 'right' or 'left'; scale: the hand scale in metres (0: from the "
           "calibration, else estimated online as serve does); calibration: calibration.json (default: MODEL/calibration.json if present); "
           "kinematic_fit: 'auto' (on when MODEL has the hand 'fingertrack adapt' fitted, hand.json), 'on' or 'off': the joints fitted onto "
           "that hand frame by frame, as solve and serve do (docs/adapt.md); labeller_orders: 1 (the network once) or 5 (five orders of "
           "the markers averaged, as solve --labeller-orders 5; docs/real-hands.md)")
      .def("process", &PyTracker::process, py::arg("markers"), py::arg("body_pos"), py::arg("body_quat_xyzw"), py::arg("time_s"),
           py::arg("body_valid") = true, "One frame: markers (N, 3) world metres in any order, the rigid body's position (3,) and quaternion (x, y, z, w); returns a Frame")
      .def("solve", &PyTracker::solve, py::arg("markers"), py::arg("body_pos"), py::arg("body_quat_xyzw"), py::arg("times"), py::arg("body_valid") = py::none(),
           py::arg("labels") = "online",
           "Every frame of a take: markers (F, M, 3) with NaN where unseen, one column per marker track; returns a dict of arrays "
           "joints (F, 20, 3), centres, marker_of_finger (F, 5) as columns of markers, confidence (F, 5), flags (F,). labels='online': "
           "as process() frame by frame (what serve gives); 'whole_take': as `fingertrack solve` by default, the labels the whole take "
           "supports best (frames it leaves ambiguous flagged), on fresh trackers; times evenly spaced")
      .def("calibrate_from_motion", &PyTracker::calibrate_from_motion, py::arg("markers"), py::arg("body_pos"), py::arg("body_quat_xyzw"),
           py::arg("times"), py::arg("body_valid") = py::none(), py::arg("marker_diameter_mm") = 4.0, py::arg("output") = py::none(),
           "The rigid body's mounting fitted from any 30 s of varied motion, as `fingertrack calibrate --from-motion` (no flat hand "
           "needed): the arrays as solve() takes them (times evenly spaced), the tracker's model, side and frame; returns a dict "
           "(hand_T_body_q_xyzw, hand_T_body_t, scale_m, turned_deg and moved_m from the tracker's frame, the fit's figures) and writes "
           "calibration.json to output if given (then Tracker(calibration=output)). The tracker itself is not changed")
      .def("reset", &PyTracker::reset, "Forget the history: the next frame starts afresh")
      .def_property_readonly("side", &PyTracker::side)
      .def_property_readonly("kinematic_fit", &PyTracker::kinematic_fit, "whether the joints are fitted onto an adapted model's hand")
      .def_property_readonly("scale", &PyTracker::scale, "the configured scale (m); 0 while estimated online");

  m.def(
      "bone_rotations",
      [](py::array_t<double, py::array::c_style | py::array::forcecast> joints, bool left) {
        need_shape(joints, {kJoints, 3}, "joints");
        const auto J = joints.unchecked<2>();
        std::array<Eigen::Vector3f, kJoints> p;
        for (int j = 0; j < kJoints; ++j) p[j] = Eigen::Vector3f(float(J(j, 0)), float(J(j, 1)), float(J(j, 2)));
        const auto r = bone_rotations(p, left ? Side::Left : Side::Right);
        py::array_t<double> out({py::ssize_t{kJoints}, py::ssize_t{4}});
        auto O = out.mutable_unchecked<2>();
        for (int j = 0; j < kJoints; ++j) O(j, 0) = r[j].x(), O(j, 1) = r[j].y(), O(j, 2) = r[j].z(), O(j, 3) = r[j].w();
        return out;
      },
      py::arg("joints"), py::arg("left") = false,
      "Rotations (20, 4) x y z w of the bones that start at each joint of joints (20, 3) (e.g. a Frame's centres): x along the bone to "
      "the next joint, y towards the back of the hand, z = x cross y; a tip takes its last bone's (what OSC sends, docs/osc.md)");
  m.def("read_take", &read_take_py, py::arg("path"), py::arg("rigid_body") = "Hand",
        "Read a take (C3D, Motive CSV, Qualisys TSV, BVH) as numpy arrays: markers (F, M, 3) metres with NaN where unseen, names, labelled, "
        "times, rate, rigid_bodies {name: pos (F, 3), quat_xyzw (F, 4), valid (F,), mean_error (F,)}");

  // A long C3D block by block: read_take of a 10-minute Motive-style cloud would be a dense
  // (F, M, 3) array of gigabytes.
  py::class_<C3dReader>(m, "C3dReader",
                        "A C3D file read block by block: names and the rest when opened, the positions of any points over any frames when asked")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("frames", [](const C3dReader& r) { return r.layout().frames; })
      .def_property_readonly("rate", [](const C3dReader& r) { return r.layout().rate; })
      .def_property_readonly("start_time", [](const C3dReader& r) { return r.layout().start_time; })
      .def_property_readonly("names",
                             [](const C3dReader& r) {
                               py::list l;
                               for (const auto& mk : r.layout().markers) l.append(mk.name);
                               return l;
                             })
      .def_property_readonly("labelled",
                             [](const C3dReader& r) {
                               py::array_t<bool> a(static_cast<py::ssize_t>(r.layout().markers.size()));
                               for (size_t i = 0; i < r.layout().markers.size(); ++i) a.mutable_at(static_cast<py::ssize_t>(i)) = r.layout().markers[i].labelled;
                               return a;
                             })
      .def_property_readonly("meta",
                             [](const C3dReader& r) {
                               py::dict d;
                               for (const auto& [k, v] : r.layout().meta) d[py::str(k)] = v;
                               return d;
                             })
      .def(
          "read",
          [](C3dReader& r, size_t first, size_t count, std::optional<std::vector<size_t>> points) {
            std::vector<size_t> idx;
            if (points) idx = *points;
            else
              for (size_t i = 0; i < r.layout().markers.size(); ++i) idx.push_back(i);
            std::vector<Vec3> buf(idx.size() * count);
            r.read(first, count, idx, buf.data());
            py::array_t<double> out({static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(idx.size()), py::ssize_t{3}});
            auto O = out.mutable_unchecked<3>();
            for (size_t k = 0; k < idx.size(); ++k)
              for (size_t f = 0; f < count; ++f)
                for (int a = 0; a < 3; ++a) O(static_cast<py::ssize_t>(f), static_cast<py::ssize_t>(k), a) = buf[k * count + f][a];
            return out;
          },
          py::arg("first"), py::arg("count"), py::arg("points") = py::none(),
          "Positions (count, len(points), 3) in metres, NaN where unseen, of frames first .. first + count - 1 of the points (indices into "
          "names; all by default). IndexError for frames or points the file does not have");

  // The library's errors as Python's: a bad file, model or calibration (FormatError, naming the
  // file and the line, byte or key) and bad arguments as ValueError; the rest as RuntimeError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FormatError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}
