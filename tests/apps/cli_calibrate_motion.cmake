# calibrate --from-motion: the rigid body's mounting from any motion of the hand (no flat hand),
# on a simulated left hand whose rigid body sits 4 degrees and 23 mm off the hand frame, and on
# the real Qualisys capture (fitted on its first 30 s, checked on the last 30 s).
include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)
file(MAKE_DIRECTORY ${DIR})

# eval_json(LABELS MM): the label accuracy and mm per joint of the last run's `eval --json`.
function(eval_json labels mm)
  string(JSON l GET "${OUT}" label_accuracy)
  set(${labels} "${l}" PARENT_SCOPE)
  string(JSON m ERROR_VARIABLE none GET "${OUT}" mm_per_joint)
  set(${mm} "${m}" PARENT_SCOPE)
endfunction()

set(mount --hand-seed 5004 --side left --mount-rotation 20 --mount-offset 12)
run(${BIN} synth --layout live5 --seconds 30 --seed 104 ${mount} -o ${DIR}/motion.c3d)
run(${BIN} synth --layout train20 --seconds 30 --seed 204 ${mount} -o ${DIR}/other20.c3d)
# A cloud: its fingertips labelled by solve first (the side from the take's names; the real
# capture below has none and is tested from its fingertips).
run(${BIN} calibrate ${DIR}/motion.c3d -o ${DIR}/motion-cal.json --from-motion)
expect("calibrated from the motion of 240 frames \\([0-9]+ with all five fingertips: labelled by solve with the model.*\\), left hand \\(from the take's names\\)")
expect("mounting rotation [0-9.]+ degrees, offset [0-9.]+ mm \\(\\+- [0-9.]+ degrees, [0-9.]+ mm; [0-9.]+ degrees, [0-9.]+ mm from the rigid body's frame\\)")
file(READ ${DIR}/motion-cal.json cal)
string(JSON method GET "${cal}" method)
string(JSON side GET "${cal}" side)
if(NOT method STREQUAL "from-motion" OR NOT side STREQUAL "left")
  message(FATAL_ERROR "calibrate --from-motion wrote method '${method}', side '${side}': ${cal}")
endif()
# Another motion of the same hand and mounting, scored by eval with the true labels: the
# calibration takes the error per joint down by more than a third (8.9 -> 4.9 mm when written).
run(${BIN} eval ${DIR}/other20.c3d --side left --json)
eval_json(labels_plain mm_plain)
run(${BIN} eval ${DIR}/other20.c3d --side left --calibration ${DIR}/motion-cal.json --json)
eval_json(labels_cal mm_cal)
# (cmake's math() is integer-only: the scaled comparison is a python one-liner)
execute_process(COMMAND python3 -c "import sys; p, c, lp, lc = map(float, sys.argv[1:]); sys.exit(0 if c < 0.67 * p and lc >= lp else 1)"
                        ${mm_plain} ${mm_cal} ${labels_plain} ${labels_cal} RESULT_VARIABLE better)
if(NOT better EQUAL 0)
  message(FATAL_ERROR "eval with the calibration from motion: ${mm_cal} mm per joint, labels ${labels_cal}; without: ${mm_plain} mm, ${labels_plain}")
endif()

# Refused: options of the other method, and too few frames to fit (the file named).
run_fails("--any-pose is the flat hand's" ${BIN} calibrate ${DIR}/motion.c3d -o ${DIR}/x.json --from-motion --any-pose)
run_fails("--model and --calibration go with --from-motion" ${BIN} calibrate ${DIR}/motion.c3d -o ${DIR}/x.json --model ${SRC}/models/default)
run_fails("motion.c3d: .*frames with the rigid body and all five fingertips known: [0-9]+" ${BIN} calibrate ${DIR}/motion.c3d -o ${DIR}/x.json --from-motion --seconds 0.05)

if(EXISTS ${FIXTURES}/qualisys-tsv/hand_recording.tsv)
  # Real: the capture has no flat hand (calibrate refuses it); from the motion of its first 30 s
  # the labeller names every frame of its last 30 s right (99.36 % in the rigid body's frame).
  run(python3 ${SRC}/scripts/split-tsv ${FIXTURES}/qualisys-tsv/hand_recording.tsv 3000 ${DIR}/first.tsv ${DIR}/second.tsv)
  run(${BIN} calibrate ${DIR}/first.tsv -o ${DIR}/real-cal.json --from-motion)
  expect("the take's fingertip labels\\), right hand \\(from the fingertips")
  run(${BIN} eval ${DIR}/second.tsv --side right --json)
  eval_json(real_plain _)
  run(${BIN} eval ${DIR}/second.tsv --side right --calibration ${DIR}/real-cal.json --json)
  eval_json(real_cal _)
  execute_process(COMMAND python3 -c "import sys; p, c = map(float, sys.argv[1:]); sys.exit(0 if c >= 0.999 and c > p else 1)" ${real_plain} ${real_cal}
                  RESULT_VARIABLE real_better)
  if(NOT real_better EQUAL 0)
    message(FATAL_ERROR "real capture, single-frame labels of its last 30 s: ${real_cal} with the calibration from its first 30 s, ${real_plain} without")
  endif()
endif()
