/* fingertrack C API: the real-time hand tracker for game engines and native plugins.
 *
 * Opaque handles, create/free pairs, int status codes (0 = success), a thread-local
 * last-error message, no exception crosses this boundary. Units: metres and seconds.
 * Quaternions are x, y, z, w (OptiTrack's order). Joints come in the order
 * finger-major (Thumb, Index, Middle, Ring, Pinky), proximal to distal
 * (thumb CMC, MCP, IP, Tip; fingers MCP, PIP, DIP, Tip): 20 joints, 60 floats. */
#ifndef FINGERTRACK_H
#define FINGERTRACK_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#if defined(FINGERTRACK_BUILDING)
#define FT_API __declspec(dllexport)
#else
#define FT_API __declspec(dllimport) /* a consumer of fingertrack.dll */
#endif
#else
#define FT_API __attribute__((visibility("default")))
#endif

#define FT_VERSION_MAJOR 0
#define FT_VERSION_MINOR 6
#define FT_VERSION_PATCH 0
#define FT_VERSION ((FT_VERSION_MAJOR << 16) | (FT_VERSION_MINOR << 8) | FT_VERSION_PATCH)

#define FT_OK 0
#define FT_ERROR_ARGUMENT 1   /* a null pointer or a bad value */
#define FT_ERROR_MODEL 2      /* the model bundle could not be read */
#define FT_ERROR_VERSION 3    /* header and library disagree */
#define FT_ERROR_INTERNAL 4

/* Frame flags (ft_frame.flags), as in fingertrack/runtime/tracker.h. */
#define FT_FLAG_BODY_LOST 1u
#define FT_FLAG_BODY_JUMP 2u
#define FT_FLAG_TIP_OCCLUDED 4u
#define FT_FLAG_EXTRA_CANDIDATES 8u
#define FT_FLAG_LOW_CONFIDENCE 16u
#define FT_FLAG_OUT_OF_RANGE 32u
#define FT_FLAG_NOT_INITIALISED 64u
#define FT_FLAG_FROM_HISTORY 128u
#define FT_FLAG_AMBIGUOUS 256u  /* offline (solve): the whole take fits another labelling of this frame almost as well */

typedef struct ft_tracker ft_tracker;
typedef struct ft_model ft_model; /* the networks of a model directory: immutable, shared by trackers (1.3) */

typedef struct ft_options {
  int left_hand;           /* 0 right, 1 left */
  float scale;             /* hand scale in metres; 0: the model's default */
  int smoothing;           /* 1: One Euro filter on the joints */
  float mount_xyzw[4];     /* rigid-body mounting rotation hand_T_body (x, y, z, w); all 0: identity */
  float mount_t[3];        /* its translation (m) */
} ft_options;

typedef struct ft_frame {
  float joints[60];        /* 20 joints as skin markers, x y z, world frame (the tips: the measured markers) */
  float confidence[5];     /* per finger, 0..1 */
  unsigned finger_flags[5];
  unsigned flags;
  float centres[60];       /* 20 joint centres (the tips: the end of the bone), to drive a skeleton; */
  int has_centres;         /* 1 when the model predicts them (trained on simulated hands), else 0 and centres = joints */
} ft_frame;

/* Library version as FT_VERSION encodes it. */
FT_API int ft_version(void);
/* Checks that the header a caller compiled against matches the library: pass FT_VERSION. */
FT_API int ft_check_version(int header_version);
/* The last error of this thread, or "" (never NULL). */
FT_API const char* ft_last_error(void);
/* Fills options with the defaults. */
FT_API void ft_default_options(ft_options* options);
/* Creates a tracker from a model directory (NULL: the default model), with a model of its own. */
FT_API int ft_tracker_create(const char* model_dir, const ft_options* options, ft_tracker** out);
/* Loads a model directory (NULL: the default model) once, to share: any number of trackers
 * (one per hand, on any threads) on one model. A model may be freed while trackers made from
 * it live: they keep it. (Since 0.3.) */
FT_API int ft_model_load(const char* model_dir, ft_model** out);
FT_API void ft_model_free(ft_model* model);
/* Creates a tracker on a shared model: only its state is new. (Since 0.3.) */
FT_API int ft_tracker_create_with_model(const ft_model* model, const ft_options* options, ft_tracker** out);
FT_API void ft_tracker_free(ft_tracker* tracker);
/* One frame: body_valid, the rigid body's position (3) and rotation (x y z w), and
 * marker_count unlabelled markers (3 floats each). Allocation-free. */
FT_API int ft_tracker_process(ft_tracker* tracker, double time, int body_valid, const float* body_position,
                              const float* body_xyzw, const float* markers, int marker_count, ft_frame* out);
FT_API int ft_tracker_reset(ft_tracker* tracker);
/* (0.4) Rotations (x y z w, 4 floats each, joint order) of the bones that start at each of 20
 * joints given as 60 floats (e.g. ft_frame.centres), in the joints' frame: x along the bone to the
 * next joint, y towards the back of the hand, z = x cross y; a tip takes its last bone's. What
 * serve sends over OSC (docs/osc.md). Allocation-free. */
FT_API int ft_bone_rotations(const float* joints, int left_hand, float* out_xyzw);

/* (0.5) An adapted model (`fingertrack adapt`, docs/adapt.md) holds its person's hand
 * (hand.json) and the rigid body's mounting it lives in (calibration.json). */
/* 1 when the model directory has a fitted hand (hand.json), else 0. */
FT_API int ft_model_has_hand(const ft_model* model);
/* Sets options' mounting, scale and side from the model directory's calibration.json (what
 * `solve` and `serve` read from it); FT_ERROR_MODEL when it has none. */
FT_API int ft_model_calibration(const ft_model* model, ft_options* options);
/* The kinematic fit: each frame's predicted joints fitted onto the model's hand (its bone
 * lengths, knuckles and thumb), as `solve` and `serve` do with such a model; ft_frame's joints
 * and centres are then the fitted hand's (has_centres 1). A tracker on a model with a hand
 * starts with it on when its side and mounting are the calibration's (ft_model_calibration),
 * else off. on = 1 turns it on, FT_ERROR_ARGUMENT naming what differs when it cannot be (no
 * hand, another side or mounting); on = 0 off. */
FT_API int ft_tracker_set_kinematic_fit(ft_tracker* tracker, int on);
/* 1 while the kinematic fit is on, 0 when off (or tracker NULL). */
FT_API int ft_tracker_kinematic_fit(const ft_tracker* tracker);

/* (0.6) How many orders of the five markers the labeller sees in each frame: 1, the network once
 * (the default), or 5, the five cyclic shifts of the markers sorted by azimuth, averaged: labels
 * that do not depend on the order the markers come in (docs/real-hands.md, "The labeller in five
 * orders"; about 1.4 us more a frame). The tracker starts afresh, as after ft_tracker_reset;
 * FT_ERROR_ARGUMENT for another count. */
FT_API int ft_tracker_set_labeller_orders(ft_tracker* tracker, int orders);
/* The tracker's labeller orders (1 or 5); 0 when tracker is NULL. */
FT_API int ft_tracker_labeller_orders(const ft_tracker* tracker);

#ifdef __cplusplus
}
#endif
#endif
