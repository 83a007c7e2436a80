/* A minimal engine-side loop in C: load a model bundle, create a tracker on it, feed it frames,
 * read the 20 joints. A model directory with a calibration.json (fingertrack calibrate, or
 * adapt) gives the rigid body's mounting; one that adapt made also fits the joints onto its
 * person's hand. Build: see examples/CMakeLists.txt (target example_track_c).
 * Run: build/release/examples/example_track_c models/default */
#include <stdio.h>

#include "fingertrack/fingertrack.h"

int main(int argc, char** argv) {
  if (ft_check_version(FT_VERSION) != FT_OK) {
    fprintf(stderr, "%s\n", ft_last_error());
    return 1;
  }
  ft_model* model = NULL;
  if (ft_model_load(argc > 1 ? argv[1] : NULL, &model) != FT_OK) {
    fprintf(stderr, "cannot load the model: %s\n", ft_last_error());
    return 1;
  }
  ft_options opt;
  ft_default_options(&opt);
  if (ft_model_calibration(model, &opt) != FT_OK) ft_default_options(&opt); /* none: the rigid body's frame is the hand's */
  ft_tracker* tracker = NULL;
  if (ft_tracker_create_with_model(model, &opt, &tracker) != FT_OK) {
    fprintf(stderr, "cannot create tracker: %s\n", ft_last_error());
    return 1;
  }
  printf("kinematic fit %s\n", ft_tracker_kinematic_fit(tracker) ? "on (an adapted model: its person's hand)" : "off");
  /* One frame as Motive would deliver it: the rigid body (position, quaternion x y z w)
   * and five unlabelled markers in metres. A right hand, palm down, fingers along +x. */
  const float body_position[3] = {0.0f, 1.0f, 0.0f};
  const float body_rotation[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  const float markers[15] = {0.06f, 0.95f, -0.08f, 0.14f, 0.97f, -0.03f, 0.15f, 0.97f, 0.0f,
                             0.14f, 0.97f, 0.02f,  0.12f, 0.97f, 0.045f};
  ft_frame frame;
  for (int i = 0; i < 3; ++i)
    if (ft_tracker_process(tracker, i / 240.0, 1, body_position, body_rotation, markers, 5, &frame) != FT_OK) {
      fprintf(stderr, "process failed: %s\n", ft_last_error());
      return 1;
    }
  static const char* names[20] = {"Thumb_CMC", "Thumb_MCP", "Thumb_IP", "Thumb_Tip", "Index_MCP", "Index_PIP", "Index_DIP",
                                  "Index_Tip", "Middle_MCP", "Middle_PIP", "Middle_DIP", "Middle_Tip", "Ring_MCP", "Ring_PIP",
                                  "Ring_DIP", "Ring_Tip", "Pinky_MCP", "Pinky_PIP", "Pinky_DIP", "Pinky_Tip"};
  printf("flags 0x%02x\n", frame.flags);
  for (int j = 0; j < 20; ++j)
    printf("%-11s %8.4f %8.4f %8.4f\n", names[j], frame.joints[3 * j], frame.joints[3 * j + 1], frame.joints[3 * j + 2]);
  ft_tracker_free(tracker);
  ft_model_free(model);
  return 0;
}
