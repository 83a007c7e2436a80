#include <exception>
#include <memory>
#include <new>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/fingertrack.h"
#include "fingertrack/core/joint_frames.h"
#include "fingertrack/runtime/tracker.h"

// The public flags are the tracker's: one definition, checked here.
static_assert(FT_FLAG_BODY_LOST == ft::kFlagBodyLost && FT_FLAG_BODY_JUMP == ft::kFlagBodyJump && FT_FLAG_TIP_OCCLUDED == ft::kFlagTipOccluded &&
              FT_FLAG_EXTRA_CANDIDATES == ft::kFlagExtraCandidates && FT_FLAG_LOW_CONFIDENCE == ft::kFlagLowConfidence &&
              FT_FLAG_OUT_OF_RANGE == ft::kFlagOutOfRange && FT_FLAG_NOT_INITIALISED == ft::kFlagNotInitialised &&
              FT_FLAG_FROM_HISTORY == ft::kFlagFromHistory && FT_FLAG_AMBIGUOUS == ft::kFlagAmbiguous && ft::kTrackerFlags == 9,
              "FT_FLAG_* in fingertrack.h must match ft::TrackerFlag");

struct ft_tracker {
  ft::Tracker tracker;
  ft::FrameOutput out;
};
struct ft_model {
  std::shared_ptr<const ft::TrackerModel> model;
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
int load_model(const char* model_dir, std::shared_ptr<const ft::TrackerModel>& model) {
  try {
    model = ft::TrackerModel::load(ft::read_bundle(model_dir ? model_dir : ft::default_model_dir()));
  } catch (const std::exception& e) {
    return fail(FT_ERROR_MODEL, e.what());
  }
  return FT_OK;
}
}  // namespace

int ft_model_load(const char* model_dir, ft_model** out) {
  if (!out) return fail(FT_ERROR_ARGUMENT, "ft_model_load: out is NULL");
  *out = nullptr;
  return guarded([&] {
    std::shared_ptr<const ft::TrackerModel> m;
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
    *out = new ft_tracker{ft::Tracker(model->model, config_from(options)), {}};
    return FT_OK;
  });
}

int ft_tracker_create(const char* model_dir, const ft_options* options, ft_tracker** out) {
  if (!out) return fail(FT_ERROR_ARGUMENT, "ft_tracker_create: out is NULL");
  *out = nullptr;
  return guarded([&] {
    std::shared_ptr<const ft::TrackerModel> m;
    if (const int rc = load_model(model_dir, m); rc != FT_OK) return rc;
    *out = new ft_tracker{ft::Tracker(std::move(m), config_from(options)), {}};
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
  return FT_OK;
}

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
