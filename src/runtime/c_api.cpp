#include <exception>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/fingertrack.h"
#include "fingertrack/core/joint_frames.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/runtime/fit_frame.h"

// The public flags are the tracker's: one definition, checked here.
static_assert(FT_FLAG_BODY_LOST == ft::kFlagBodyLost && FT_FLAG_BODY_JUMP == ft::kFlagBodyJump && FT_FLAG_TIP_OCCLUDED == ft::kFlagTipOccluded &&
              FT_FLAG_EXTRA_CANDIDATES == ft::kFlagExtraCandidates && FT_FLAG_LOW_CONFIDENCE == ft::kFlagLowConfidence &&
              FT_FLAG_OUT_OF_RANGE == ft::kFlagOutOfRange && FT_FLAG_NOT_INITIALISED == ft::kFlagNotInitialised &&
              FT_FLAG_FROM_HISTORY == ft::kFlagFromHistory && FT_FLAG_AMBIGUOUS == ft::kFlagAmbiguous && ft::kTrackerFlags == 9,
              "FT_FLAG_* in fingertrack.h must match ft::TrackerFlag");

// A model directory: its networks, and an adapted model's hand with the calibration it lives in.
struct ModelDir {
  std::shared_ptr<const ft::TrackerModel> model;
  std::string dir;
  std::optional<ft::sim::HandParams> hand;
  std::optional<ft::CalibrationFile> cal;
};
struct ft_model {
  std::shared_ptr<const ModelDir> m;
};
struct ft_tracker {
  ft::Tracker tracker;
  ft::FrameOutput out;
  std::shared_ptr<const ModelDir> m;
  ft::TrackerConfig cfg;
  std::optional<ft::sim::KinematicFit> fit;  // engaged while the kinematic fit is on
  ft::Pose world_T_body;                     // the last valid one (the tracker holds a lost body's frame)
};

namespace {
thread_local std::string g_error;

int fail(int code, const std::string& msg) {
  g_error = msg;
  return code;
}

template <class F>
int guarded(F&& f) {
  try {
    g_error.clear();
    return f();
  } catch (const std::bad_alloc&) {
    return fail(FT_ERROR_INTERNAL, "out of memory");
  } catch (const std::exception& e) {
    return fail(FT_ERROR_INTERNAL, e.what());
  } catch (...) {
    return fail(FT_ERROR_INTERNAL, "unknown error");
  }
}
}  // namespace

extern "C" {

int ft_version(void) { return FT_VERSION; }

int ft_check_version(int header_version) {
  // Same major; a program built against an older minor (fewer calls) runs on a newer library.
  if (header_version >> 16 != FT_VERSION >> 16 || (header_version >> 8 & 0xff) > (FT_VERSION >> 8 & 0xff))
    return fail(FT_ERROR_VERSION, "header version " + std::to_string(header_version) + " does not match library " + std::to_string(FT_VERSION));
  return FT_OK;
}

const char* ft_last_error(void) { return g_error.c_str(); }

void ft_default_options(ft_options* o) {
  if (!o) return;
  *o = ft_options{};
}

namespace {
ft::TrackerConfig config_from(const ft_options* options) {
  ft::TrackerConfig cfg;
  if (options) {
    cfg.side = options->left_hand != 0 ? ft::Side::Left : ft::Side::Right;
    cfg.scale = options->scale;
    cfg.smoothing = options->smoothing != 0;
    const float* q = options->mount_xyzw;
    if (q[0] != 0 || q[1] != 0 || q[2] != 0 || q[3] != 0) cfg.hand_T_body.q = ft::quat_from_xyzw(q[0], q[1], q[2], q[3]).normalized();
    cfg.hand_T_body.t = ft::Vec3(options->mount_t[0], options->mount_t[1], options->mount_t[2]);
  }
  return cfg;
}
// Reads and checks a model directory; FT_ERROR_MODEL with the reason when it cannot be used.
int load_model(const char* model_dir, std::shared_ptr<const ModelDir>& out) {
  try {
    auto m = std::make_shared<ModelDir>();
    m->dir = model_dir ? model_dir : ft::default_model_dir();
    m->model = ft::TrackerModel::load(ft::read_bundle(m->dir));
    if (std::filesystem::exists(m->dir + "/calibration.json")) m->cal = ft::read_calibration(m->dir + "/calibration.json");
    if (std::filesystem::exists(m->dir + "/hand.json")) {
      if (!m->cal) throw std::invalid_argument(m->dir + "/hand.json: the fitted hand lives in the frame of calibration.json, which " + m->dir + " lacks");
      m->hand = ft::sim::read_hand_json(m->dir + "/hand.json");
    }
    out = std::move(m);
  } catch (const std::exception& e) {
    return fail(FT_ERROR_MODEL, e.what());
  }
  return FT_OK;
}

// Why the kinematic fit cannot run on this tracker ("" when it can): the hand's side and frame.
std::string fit_mismatch(const ft_tracker& t) {
  const ModelDir& m = *t.m;
  if (!m.hand) return m.dir + " has no fitted hand (hand.json of fingertrack adapt)";
  if (m.hand->side != t.cfg.side)
    return m.dir + "/hand.json: fitted on a " + std::string(ft::side_name(m.hand->side)) + " hand, the tracker is for a " +
           std::string(ft::side_name(t.cfg.side)) + " one";
  // The options carry floats: the same mounting to float precision.
  const ft::Pose& a = m.cal->hand_T_body;
  const ft::Pose& b = t.cfg.hand_T_body;
  if (a.q.angularDistance(b.q) > 1e-5 || (a.t - b.t).norm() > 1e-6)
    return m.dir + "/hand.json: the fitted hand lives in the frame of " + m.dir +
           "/calibration.json, and the tracker's mounting is another (ft_model_calibration gives it)";
  return "";
}

ft_tracker* new_tracker(std::shared_ptr<const ModelDir> m, const ft_options* options) {
  const ft::TrackerConfig cfg = config_from(options);
  auto* t = new ft_tracker{ft::Tracker(m->model, cfg), {}, m, cfg, std::nullopt, {}};
  if (m->hand && fit_mismatch(*t).empty()) t->fit.emplace(*m->hand);
  return t;
}
}  // namespace

int ft_model_load(const char* model_dir, ft_model** out) {
  if (!out) return fail(FT_ERROR_ARGUMENT, "ft_model_load: out is NULL");
  *out = nullptr;
  return guarded([&] {
    std::shared_ptr<const ModelDir> m;
    if (const int rc = load_model(model_dir, m); rc != FT_OK) return rc;
    *out = new ft_model{std::move(m)};
    return FT_OK;
  });
}

void ft_model_free(ft_model* m) { delete m; }

int ft_tracker_create_with_model(const ft_model* model, const ft_options* options, ft_tracker** out) {
  if (!out) return fail(FT_ERROR_ARGUMENT, "ft_tracker_create_with_model: out is NULL");
  *out = nullptr;
  if (!model) return fail(FT_ERROR_ARGUMENT, "ft_tracker_create_with_model: model is NULL");
  return guarded([&] {
    *out = new_tracker(model->m, options);
    return FT_OK;
  });
}

int ft_tracker_create(const char* model_dir, const ft_options* options, ft_tracker** out) {
  if (!out) return fail(FT_ERROR_ARGUMENT, "ft_tracker_create: out is NULL");
  *out = nullptr;
  return guarded([&] {
    std::shared_ptr<const ModelDir> m;
    if (const int rc = load_model(model_dir, m); rc != FT_OK) return rc;
    *out = new_tracker(std::move(m), options);
    return FT_OK;
  });
}

void ft_tracker_free(ft_tracker* t) { delete t; }

int ft_tracker_process(ft_tracker* t, double time, int body_valid, const float* pos, const float* xyzw, const float* markers,
                       int marker_count, ft_frame* out) {
  if (!t || !out) return fail(FT_ERROR_ARGUMENT, "ft_tracker_process: tracker or out is NULL");
  if (marker_count < 0 || (marker_count > 0 && !markers)) return fail(FT_ERROR_ARGUMENT, "ft_tracker_process: bad markers");
  if (body_valid && (!pos || !xyzw)) return fail(FT_ERROR_ARGUMENT, "ft_tracker_process: body pose is NULL");
  ft::FrameInput in;
  in.time = time;
  in.body_valid = body_valid != 0;
  if (in.body_valid) {
    in.world_T_body.q = ft::quat_from_xyzw(xyzw[0], xyzw[1], xyzw[2], xyzw[3]).normalized();
    in.world_T_body.t = ft::Vec3(pos[0], pos[1], pos[2]);
  }
  in.markers = markers;
  in.marker_count = marker_count;
  t->tracker.process(in, t->out);
  if (in.body_valid) t->world_T_body = in.world_T_body;
  if (t->fit) ft::fit_frame(*t->fit, t->world_T_body * t->cfg.hand_T_body.inverse(), t->out);  // as solve and serve
  for (int j = 0; j < 20; ++j)
    for (int a = 0; a < 3; ++a) {
      out->joints[3 * j + a] = t->out.joints[j][a];
      out->centres[3 * j + a] = t->out.has_centres ? t->out.centres[j][a] : t->out.joints[j][a];
    }
  out->has_centres = t->out.has_centres ? 1 : 0;
  for (int f = 0; f < 5; ++f) out->confidence[f] = t->out.confidence[f], out->finger_flags[f] = t->out.finger_flags[f];
  out->flags = t->out.flags;
  return FT_OK;
}

int ft_tracker_reset(ft_tracker* t) {
  if (!t) return fail(FT_ERROR_ARGUMENT, "ft_tracker_reset: tracker is NULL");
  t->tracker.reset();
  if (t->fit) t->fit->reset();
  return FT_OK;
}

int ft_model_has_hand(const ft_model* m) { return m && m->m->hand ? 1 : 0; }

int ft_model_calibration(const ft_model* m, ft_options* o) {
  if (!m || !o) return fail(FT_ERROR_ARGUMENT, "ft_model_calibration: model or options is NULL");
  if (!m->m->cal) return fail(FT_ERROR_MODEL, m->m->dir + " has no calibration.json");
  const ft::CalibrationFile& c = *m->m->cal;
  const ft::Quat q = c.hand_T_body.q.normalized();
  o->mount_xyzw[0] = static_cast<float>(q.x()), o->mount_xyzw[1] = static_cast<float>(q.y());
  o->mount_xyzw[2] = static_cast<float>(q.z()), o->mount_xyzw[3] = static_cast<float>(q.w());
  for (int a = 0; a < 3; ++a) o->mount_t[a] = static_cast<float>(c.hand_T_body.t[a]);
  o->scale = static_cast<float>(c.scale);
  if (c.side) o->left_hand = *c.side == ft::Side::Left ? 1 : 0;
  g_error.clear();
  return FT_OK;
}

int ft_tracker_set_kinematic_fit(ft_tracker* t, int on) {
  if (!t) return fail(FT_ERROR_ARGUMENT, "ft_tracker_set_kinematic_fit: tracker is NULL");
  return guarded([&] {
    if (!on) {
      t->fit.reset();
      return FT_OK;
    }
    if (t->fit) return FT_OK;
    if (const std::string why = fit_mismatch(*t); !why.empty()) return fail(FT_ERROR_ARGUMENT, "ft_tracker_set_kinematic_fit: " + why);
    t->fit.emplace(*t->m->hand);
    return FT_OK;
  });
}

int ft_tracker_kinematic_fit(const ft_tracker* t) { return t && t->fit ? 1 : 0; }

int ft_tracker_set_labeller_orders(ft_tracker* t, int orders) {
  if (!t) return fail(FT_ERROR_ARGUMENT, "ft_tracker_set_labeller_orders: tracker is NULL");
  if (orders != 1 && orders != 5)
    return fail(FT_ERROR_ARGUMENT, "ft_tracker_set_labeller_orders: orders is " + std::to_string(orders) + ", must be 1 or 5");
  return guarded([&] {
    ft::TrackerConfig cfg = t->cfg;
    cfg.labeller_orders = orders;
    t->tracker = ft::Tracker(t->m->model, cfg);  // a fresh state on the same model
    t->cfg = cfg;
    if (t->fit) t->fit->reset();
    return FT_OK;
  });
}

int ft_tracker_labeller_orders(const ft_tracker* t) { return t ? t->cfg.labeller_orders : 0; }

int ft_bone_rotations(const float* joints, int left_hand, float* out) {
  if (!joints || !out) return fail(FT_ERROR_ARGUMENT, "ft_bone_rotations: joints or out is NULL");
  std::array<Eigen::Vector3f, 20> p;
  for (int j = 0; j < 20; ++j) p[j] = Eigen::Vector3f(joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]);
  const auto r = ft::bone_rotations(p, left_hand != 0 ? ft::Side::Left : ft::Side::Right);
  for (int j = 0; j < 20; ++j) {
    out[4 * j] = r[j].x();
    out[4 * j + 1] = r[j].y();
    out[4 * j + 2] = r[j].z();
    out[4 * j + 3] = r[j].w();
  }
  return FT_OK;
}

}  // extern "C"
