/* Drives the C API as an engine plugin would: plain C, no C++ runtime in sight. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fingertrack/fingertrack.h"

#define CHECK(c)                                           \
  do {                                                     \
    if (!(c)) {                                            \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #c); \
      return 1;                                            \
    }                                                      \
  } while (0)

int main(int argc, char** argv) {
  CHECK(argc == 2);
  CHECK(ft_check_version(FT_VERSION) == FT_OK);
  CHECK(ft_check_version(FT_VERSION + (1 << 16)) == FT_ERROR_VERSION);
  /* A program built against an older minor version runs on this library; a newer one does not. */
  CHECK(ft_check_version(FT_VERSION - (1 << 8)) == FT_OK);
  CHECK(ft_check_version(FT_VERSION + (1 << 8)) == FT_ERROR_VERSION);
  CHECK(strstr(ft_last_error(), "does not match") != NULL);
  ft_tracker* t = NULL;
  CHECK(ft_tracker_create("/nonexistent/model", NULL, &t) == FT_ERROR_MODEL);
  CHECK(t == NULL);
  CHECK(strstr(ft_last_error(), "model.json") != NULL);
  CHECK(ft_tracker_create(argv[1], NULL, NULL) == FT_ERROR_ARGUMENT);
  ft_options o;
  ft_default_options(&o);
  CHECK(ft_tracker_create(argv[1], &o, &t) == FT_OK);
  CHECK(strcmp(ft_last_error(), "") == 0);
  ft_frame out;
  /* A right hand, palm down, fingers along +x, at the origin: tips at a hand's reach. */
  const float pos[3] = {0, 1, 0}, q[4] = {0, 0, 0, 1};
  const float tips[15] = {0.06f, 0.95f, -0.08f, 0.14f, 0.97f, -0.03f, 0.15f, 0.97f, 0.0f,
                          0.14f, 0.97f, 0.02f,  0.12f, 0.97f, 0.045f};
  for (int i = 0; i < 10; ++i) CHECK(ft_tracker_process(t, i / 240.0, 1, pos, q, tips, 5, &out) == FT_OK);
  CHECK((out.flags & FT_FLAG_NOT_INITIALISED) == 0);
  for (int k = 0; k < 60; ++k) CHECK(isfinite(out.joints[k]) && isfinite(out.centres[k]));
  CHECK(out.has_centres == 0 || out.has_centres == 1);
  if (!out.has_centres)
    for (int k = 0; k < 60; ++k) CHECK(out.centres[k] == out.joints[k]);
  /* The thumb tip comes back where it was given (joint 3 = Thumb_Tip). */
  CHECK(fabsf(out.joints[9] - 0.06f) < 1e-6f);
  /* Bone rotations of the frame's centres: unit quaternions whose x axis points along each bone
   * (Index_MCP = joint 4 towards Index_PIP = joint 5). */
  float rot[80];
  CHECK(ft_bone_rotations(out.centres, 0, rot) == FT_OK);
  for (int j = 0; j < 20; ++j) {
    const float* r = rot + 4 * j;
    CHECK(fabsf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3] - 1.f) < 1e-4f);
  }
  {
    const float *r = rot + 16, *a = out.centres + 12, *b = out.centres + 15;
    const float x = r[0], y = r[1], z = r[2], w = r[3];
    const float ax[3] = {1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)}; /* R e_x */
    const float d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const float n = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    CHECK(n > 0 && fabsf((ax[0] * d[0] + ax[1] * d[1] + ax[2] * d[2]) / n - 1.f) < 1e-4f);
  }
  CHECK(ft_bone_rotations(NULL, 0, rot) == FT_ERROR_ARGUMENT);
  CHECK(ft_tracker_process(t, 0, 1, pos, NULL, tips, 5, &out) == FT_ERROR_ARGUMENT);
  CHECK(ft_tracker_process(NULL, 0, 1, pos, q, tips, 5, &out) == FT_ERROR_ARGUMENT);
  CHECK(ft_tracker_reset(t) == FT_OK);

  /* One shared model, two hands' trackers on it: each gives what a tracker with its own model
   * gives; the model may be freed first (the trackers keep it). */
  ft_model* model = NULL;
  CHECK(ft_model_load("/nonexistent/model", &model) == FT_ERROR_MODEL && model == NULL);
  CHECK(ft_model_load(argv[1], &model) == FT_OK && model != NULL);
  ft_tracker *a = NULL, *b = NULL;
  CHECK(ft_tracker_create_with_model(NULL, &o, &a) == FT_ERROR_ARGUMENT);
  CHECK(ft_tracker_create_with_model(model, &o, &a) == FT_OK);
  CHECK(ft_tracker_create_with_model(model, &o, &b) == FT_OK);
  ft_model_free(model);
  ft_frame fa, fb;
  for (int i = 0; i < 10; ++i) {
    CHECK(ft_tracker_process(t, i / 240.0, 1, pos, q, tips, 5, &out) == FT_OK);
    CHECK(ft_tracker_process(a, i / 240.0, 1, pos, q, tips, 5, &fa) == FT_OK);
    CHECK(ft_tracker_process(b, i / 240.0, 1, pos, q, tips, 5, &fb) == FT_OK);
  }
  CHECK(memcmp(&out, &fa, sizeof out) == 0 && memcmp(&fa, &fb, sizeof fa) == 0);
  /* The labeller in five orders (0.6): the markers given in another order, the same frame. */
  CHECK(ft_tracker_labeller_orders(a) == 1 && ft_tracker_labeller_orders(NULL) == 0);
  CHECK(ft_tracker_set_labeller_orders(a, 3) == FT_ERROR_ARGUMENT && strstr(ft_last_error(), "must be 1 or 5") != NULL);
  CHECK(ft_tracker_set_labeller_orders(NULL, 5) == FT_ERROR_ARGUMENT);
  CHECK(ft_tracker_set_labeller_orders(a, 5) == FT_OK && ft_tracker_labeller_orders(a) == 5);
  CHECK(ft_tracker_set_labeller_orders(b, 5) == FT_OK);
  float reversed[15];
  for (int k = 0; k < 5; ++k) memcpy(reversed + 3 * k, tips + 3 * (4 - k), 3 * sizeof(float));
  for (int i = 0; i < 10; ++i) {
    CHECK(ft_tracker_process(a, i / 240.0, 1, pos, q, tips, 5, &fa) == FT_OK);
    CHECK(ft_tracker_process(b, i / 240.0, 1, pos, q, reversed, 5, &fb) == FT_OK);
  }
  CHECK((fa.flags & FT_FLAG_NOT_INITIALISED) == 0);
  CHECK(memcmp(&fa, &fb, sizeof fa) == 0);
  ft_tracker_free(a);
  ft_tracker_free(b);
  ft_tracker_free(t);
  printf("C API: all checks passed\n");
  return 0;
}
