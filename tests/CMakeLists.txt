find_package(GTest REQUIRED)
include(GoogleTest)

set(FT_FIXTURES "${PROJECT_SOURCE_DIR}/../shared/fixtures")
# ASan and UBSan make the training and labelling tests several times slower.
if(FINGERTRACK_SANITIZE)
  set(FT_TIMEOUT 1200)
  set(FT_CLI_TIMEOUT 600)
else()
  set(FT_TIMEOUT 300)
  set(FT_CLI_TIMEOUT 120)
endif()

function(ft_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ft_sim ft_io ft_core GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE FT_FIXTURES="${FT_FIXTURES}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${FT_TIMEOUT})
endfunction()

ft_test(test_core core/test_topology.cpp core/test_stats.cpp core/test_rigid.cpp core/test_take.cpp core/test_label_filter.cpp core/test_joint_frames.cpp)
ft_test(test_io io/test_c3d.cpp io/test_motive_csv.cpp io/test_qualisys_tsv.cpp io/test_bvh.cpp io/test_truth.cpp io/test_hostile_input.cpp)
target_compile_definitions(test_io PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ft_test(test_sim sim/test_perturb.cpp sim/test_hand_model.cpp sim/test_motion.cpp sim/test_capture.cpp sim/test_calibration.cpp sim/test_render.cpp sim/test_hand_fit.cpp sim/test_kinematic_fit.cpp)
target_link_libraries(test_sim PRIVATE ft_render)
ft_test(test_train train/test_train.cpp)
target_link_libraries(test_train PRIVATE ft_train opencv_dnn opencv_core)
target_compile_definitions(test_train PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_train SYSTEM PRIVATE /usr/include/opencv4)

# A test that must exit 0 and print what it is expected to print (tests/expect_output.sh).
function(ft_expect name regex)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_output.sh "${regex}" ${ARGN})
endfunction()

# The CLI as a user runs it.
set(FT_BIN $<TARGET_FILE:fingertrack>)
set(CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli)
file(MAKE_DIRECTORY ${CLI_DIR})
ft_expect(cli.synth_help "--layout.*--seconds" ${FT_BIN} synth --help)
add_test(NAME cli.synth_info COMMAND ${CMAKE_COMMAND} -DBIN=${FT_BIN} -DDIR=${CLI_DIR} -DFIXTURES=${FT_FIXTURES} -DSRC=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_roundtrip.cmake)
# Help, exit statuses and bad input of every kind (it replaces a help test and a bad-file test
# whose expressions passed whatever the exit status).
add_test(NAME cli.input_errors COMMAND ${CMAKE_COMMAND} -DBIN=${FT_BIN} -DDIR=${CLI_DIR}/input-errors -DSRC=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_input_errors.cmake)
set_tests_properties(cli.input_errors PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})
add_test(NAME cli.adapt COMMAND ${CMAKE_COMMAND} -DBIN=${FT_BIN} -DDIR=${CLI_DIR}/adapt -DFIXTURES=${FT_FIXTURES} -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_adapt.cmake)
set_tests_properties(cli.adapt PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})
add_test(NAME cli.calibrate_from_motion COMMAND ${CMAKE_COMMAND} -DBIN=${FT_BIN} -DDIR=${CLI_DIR}/calibrate-motion -DFIXTURES=${FT_FIXTURES}
         -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_calibrate_motion.cmake)
set_tests_properties(cli.calibrate_from_motion PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})
add_test(NAME cli.progress COMMAND ${CMAKE_COMMAND} -DBIN=${FT_BIN} -DDIR=${CLI_DIR}/progress -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_progress.cmake)
set_tests_properties(cli.progress PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})

ft_test(test_runtime runtime/test_tracker.cpp runtime/test_solve.cpp runtime/test_tracker_stages.cpp)
target_link_libraries(test_runtime PRIVATE ft_runtime)  # golden data stored: no LibTorch
target_compile_definitions(test_runtime PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_runtime PRIVATE ${PROJECT_SOURCE_DIR}/src)
enable_language(C)
add_executable(test_c_api runtime/test_c_api.c)
target_link_libraries(test_c_api PRIVATE fingertrack_c m)
ft_expect(c_api "all checks passed" $<TARGET_FILE:test_c_api> ${PROJECT_SOURCE_DIR}/models/default)
ft_test(test_c_api_hand runtime/test_c_api_hand.cpp)
target_link_libraries(test_c_api_hand PRIVATE fingertrack_c)
target_compile_definitions(test_c_api_hand PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME runtime.no_torch COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:fingertrack_c> -P ${CMAKE_CURRENT_SOURCE_DIR}/runtime/no_torch.cmake)
ft_expect(example_track_c "Pinky_Tip" $<TARGET_FILE:example_track_c> ${PROJECT_SOURCE_DIR}/models/default)

ft_test(test_live live/test_natnet.cpp live/test_live_net.cpp live/test_sequencer.cpp live/test_hostile_net.cpp live/test_adapt_switch.cpp)
target_link_libraries(test_live PRIVATE ft_live ft_live_proto PkgConfig::LIBLO)
target_compile_definitions(test_live PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_live PRIVATE ${PROJECT_SOURCE_DIR}/src)  # live/service_testing.h
ft_expect(live.cli "3 passed, 0 failed" bash ${CMAKE_CURRENT_SOURCE_DIR}/live/live_cli.sh ${FT_BIN} ${CMAKE_CURRENT_BINARY_DIR}/live-cli)
ft_expect(live.serve_adapt "4 passed, 0 failed" bash ${CMAKE_CURRENT_SOURCE_DIR}/live/serve_adapt.sh ${FT_BIN} ${CMAKE_CURRENT_BINARY_DIR}/serve-adapt)
set_tests_properties(live.cli PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})

# The browser hand in headless Chromium (playwright-core from web/node_modules; scripts/build-web).
add_test(NAME web.synth_take COMMAND ${FT_BIN} synth --layout live5 --seconds 20 --seed 21 -o ${CMAKE_CURRENT_BINARY_DIR}/web-take.c3d)
set_tests_properties(web.synth_take PROPERTIES FIXTURES_SETUP web_take)
ft_expect(web.viewer " passed, 0 failed" node ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.test.mjs ${FT_BIN} ${CMAKE_CURRENT_BINARY_DIR}/web-take.c3d
          ${CMAKE_CURRENT_BINARY_DIR}/viewer.png 25600 25601)
# Headless Chromium renders WebGL in software: a screenshot takes up to 20 s on 2 busy cores.
set_tests_properties(web.viewer PROPERTIES FIXTURES_REQUIRED web_take TIMEOUT 300)

# Labelling by reference on the real Qualisys capture with its labels stripped.
if(EXISTS ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv)
  ft_expect(cli.label_reference_qualisys "against the stripped labels: (100\\.000|99\\.9[0-9]*) %" ${FT_BIN} label
            ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv --strip-labels -o ${CLI_DIR}/qualisys-relabelled.csv)
  # The same with the stripped trajectories swapping where two markers pass within 30 mm (a
  # capture system's swaps; 214 of them): still labelled by its markers (docs/experiments.md).
  ft_expect(cli.label_reference_qualisys_swaps "[1-9][0-9][0-9]+ swaps.*against the stripped labels: (100\\.000|99\\.99[0-9]*) %" ${FT_BIN} label
            ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv --strip-labels --swap-within 30 -o ${CLI_DIR}/qualisys-relabelled-swaps.csv)
  # The real capture with ghosts added at synth's rate (perturb): solve still labels it (seed 1:
  # 100 % over the whole take, docs/real-hands.md, "The real capture with ghosts added").
  ft_expect(cli.perturb_qualisys "added [0-9]+ ghosts.*wrote .*labels against the truth: (100\\.000|99\\.9[0-9]*) %" bash -c
            "${FT_BIN} perturb ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv -o ${CLI_DIR}/qualisys-ghosts.c3d --ghosts 0.3 --seed 1 && ${FT_BIN} solve ${CLI_DIR}/qualisys-ghosts.c3d --strip-labels -o ${CLI_DIR}/qualisys-ghosts-solved.csv")
  # Ten times synth's ghosts, seed 15: a ghost behind the ring tip taken for it as the tip stepped
  # on (frame 5916); once the ghost goes the tip is taken back (live: no run over 0.25 s; 0.47 s
  # before the tracker's fork rule, docs/real-hands.md).
  ft_expect(cli.perturb_qualisys_ghosts_seed15 "added [0-9]+ ghosts.*labels against the truth: 99\\.9[0-9]* % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} perturb ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv -o ${CLI_DIR}/qualisys-ghosts15.c3d --ghosts 3 --seed 15 && ${FT_BIN} solve ${CLI_DIR}/qualisys-ghosts15.c3d --strip-labels --online -o ${CLI_DIR}/qualisys-ghosts15-solved.csv")
  # Seed 16: middle and ring tips hidden 0.46 s come back one after the other into each other's
  # tracks, the labeller trades them, and a ghost appears where the ring's tip was lost; the
  # second look looks where the finger the track now is lost its tip (live: no run over 0.25 s;
  # 0.98 s before, docs/real-hands.md).
  ft_expect(cli.perturb_qualisys_ghosts_seed16 "added [0-9]+ ghosts.*labels against the truth: 99\\.9[0-9]* % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} perturb ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv -o ${CLI_DIR}/qualisys-ghosts16.c3d --ghosts 3 --seed 16 && ${FT_BIN} solve ${CLI_DIR}/qualisys-ghosts16.c3d --strip-labels --online -o ${CLI_DIR}/qualisys-ghosts16-solved.csv")
  # eval of the capture's five labelled tips (no joint markers): the labeller alone, single
  # frames, its side from the tips (98.29 %, docs/real-hands.md).
  ft_expect(cli.eval_qualisys_tips "fingertips only: the labels of single frames scored.*label_accuracy: +9[89]\\.[0-9]+ %.*pose: not measured.*side: .*right \\(from the fingertips" ${FT_BIN} eval ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv)
  # The same in five orders of the markers (TrackerConfig::labeller_orders): 100.000 % (98.29 % once).
  ft_expect(cli.eval_qualisys_tips_five_orders "labeller: assignment, in five orders of the markers.*label_accuracy: +(100\\.0000|99\\.9[0-9]*) %" ${FT_BIN} eval
            ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv --labeller-orders 5)
  # Markers seen as one where they pass within 18 mm (12 mm markers: a 6 mm gap), real motion:
  # solve still labels the whole take (100.000 %, no run over 0.25 s; docs/real-hands.md).
  ft_expect(cli.perturb_merges_qualisys "saw two as one in [1-9][0-9]* stretches.*labels against the truth: (100\\.000|99\\.9[0-9]*) % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} perturb ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv -o ${CLI_DIR}/qualisys-merges.c3d --ghosts 0 --merge-within 18 --seed 1 && ${FT_BIN} solve ${CLI_DIR}/qualisys-merges.c3d --strip-labels -o ${CLI_DIR}/qualisys-merges-solved.csv")
  # At 22 mm (a 10 mm gap) the middle and ring tips come out of merges in each other's tracks;
  # the trade weighed with a doubted newcomer and a marker another track took keeping no spare
  # out give live labels with no run over 0.25 s (99.742 %; 96.768 % with 2.4-s swaps before,
  # docs/real-hands.md).
  ft_expect(cli.perturb_merges22_qualisys_live "saw two as one in [1-9][0-9]* stretches.*labels against the truth: 99\\.[5-9][0-9]* % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} perturb ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv -o ${CLI_DIR}/qualisys-merges22.c3d --ghosts 0 --merge-within 22 --seed 1 && ${FT_BIN} solve ${CLI_DIR}/qualisys-merges22.c3d --strip-labels --online -o ${CLI_DIR}/qualisys-merges22-solved.csv")
  # The capture's halves (its first and last 30 s, scripts/split-tsv), made once for the tests below.
  add_test(NAME cli.qualisys_halves COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/split-tsv ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv 3000
           ${CLI_DIR}/half-first.tsv ${CLI_DIR}/half-second.tsv)
  set_tests_properties(cli.qualisys_halves PROPERTIES FIXTURES_SETUP qualisys_halves)
  # The capture's last 30 s with ten times synth's ghosts, seed 17: a ghost beside the middle tip
  # crossing it; which of the two goes on as the ghost is decided with the tip's track (live: no
  # run over 0.25 s; 1.25 s before, docs/real-hands.md, "The tracker on the halves perturbed").
  ft_expect(cli.perturb_qualisys_half_ghosts_seed17 "added [0-9]+ ghosts.*labels against the truth: 99\\.9[0-9]* % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} perturb ${CLI_DIR}/half-second.tsv -o ${CLI_DIR}/half17.c3d --ghosts 3 --seed 17 && ${FT_BIN} solve ${CLI_DIR}/half17.c3d --strip-labels --side right --online -o ${CLI_DIR}/half17-solved.csv")
  # Seed 12 in the mounting calibrate --from-motion fits on the first 30 s: middle and ring hidden,
  # the middle's track steps to a ghost beside the index tip, and four tracks' evidence is not
  # taken while it holds it (live: no run over 0.25 s; 0.38 s before).
  ft_expect(cli.perturb_qualisys_half_fitted_seed12 "added [0-9]+ ghosts.*labels against the truth: 99\\.9[0-9]* % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, 0 longer than 0\\.25 s" bash -c
            "${FT_BIN} calibrate ${CLI_DIR}/half-first.tsv --from-motion -o ${CLI_DIR}/half12-cal.json && ${FT_BIN} perturb ${CLI_DIR}/half-second.tsv -o ${CLI_DIR}/half12.c3d --ghosts 3 --seed 12 && ${FT_BIN} solve ${CLI_DIR}/half12.c3d --strip-labels --side right --online --calibration ${CLI_DIR}/half12-cal.json -o ${CLI_DIR}/half12-solved.csv")
  # Seed 1, the last 30 s: middle and ring hidden together and back one by one, the ring's track
  # stepping 76 mm to the middle tip after 0.22 s unseen; its labels trade cheaply with the
  # middle's track, back since (TrackerConfig::reopen_s), so the label filter follows the
  # labeller at once (live: the longest run under 0.5 s; 1.41 s before).
  ft_expect(cli.perturb_qualisys_half_ghosts_seed1 "added [0-9]+ ghosts.*labels against the truth: 99\\.[0-9]+ % of [0-9]+ fingertip observations right; [0-9]+ wrong runs, [0-9]+ longer than 0\\.25 s, the longest [0-9]+ frames \\(0\\.[0-4][0-9] s\\)" bash -c
            "${FT_BIN} perturb ${CLI_DIR}/half-second.tsv -o ${CLI_DIR}/half1.c3d --ghosts 3 --seed 1 && ${FT_BIN} solve ${CLI_DIR}/half1.c3d --strip-labels --side right --online -o ${CLI_DIR}/half1-solved.csv")
  set_tests_properties(cli.perturb_qualisys_half_ghosts_seed17 cli.perturb_qualisys_half_fitted_seed12 cli.perturb_qualisys_half_ghosts_seed1
                       PROPERTIES FIXTURES_REQUIRED qualisys_halves)
  # Asked to write over its input, perturb refuses (a non-zero exit status, the reason named) and leaves it as it was.
  add_test(NAME cli.perturb_refuses_its_input COMMAND bash -c
           "cp ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv ${CLI_DIR}/perturb-in.tsv && ! ${FT_BIN} perturb ${CLI_DIR}/perturb-in.tsv -o ${CLI_DIR}/perturb-in.tsv 2> ${CLI_DIR}/perturb-err.txt && grep -q 'is the input take' ${CLI_DIR}/perturb-err.txt && cmp ${FT_FIXTURES}/qualisys-tsv/hand_recording.tsv ${CLI_DIR}/perturb-in.tsv")
endif()

# Every reader's fuzz target, run briefly without libFuzzer (tests/fuzz/standalone_main.cpp):
# the seeds and every input that once failed are replayed, then random mutations of them.
# scripts/fuzz runs the same targets under libFuzzer for hours (docs/reliability.md).
set(FT_FUZZ_SEEDS_natnet ${FT_FIXTURES}/natnet)
set(FT_FUZZ_SEEDS_c3d ${FT_FIXTURES}/c3d/my-motion.c3d)
set(FT_FUZZ_SEEDS_motive_csv ${FT_FIXTURES}/motive-csv/sample_optitrack_take_v1.21.csv)
foreach(t ${FT_FUZZ_TARGETS})
  add_executable(fuzz_${t}_run fuzz/fuzz_${t}.cpp fuzz/standalone_main.cpp)
  target_link_libraries(fuzz_${t}_run PRIVATE ft_io ft_core ft_live_proto nlohmann_json::nlohmann_json)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${t})
  foreach(s ${FT_FUZZ_SEEDS_${t}})
    if(EXISTS ${s})
      list(APPEND inputs ${s})
    endif()
  endforeach()
  add_test(NAME fuzz.${t} COMMAND fuzz_${t}_run --seconds 3 ${inputs})
  set_tests_properties(fuzz.${t} PROPERTIES TIMEOUT ${FT_CLI_TIMEOUT})
endforeach()

# The Python module, with Debian's python3 and numpy: the same frames as solve --online, batch
# solving, errors; and the example script on a simulated take.
if(FINGERTRACK_PYTHON)
  add_test(NAME python.module COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_fingertrack.py)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FINGERTRACK=${FT_BIN}" TIMEOUT ${FT_CLI_TIMEOUT})
  add_test(NAME python.example_synth COMMAND ${FT_BIN} synth --layout live5 --seconds 5 --seed 31 --side left -o ${CMAKE_CURRENT_BINARY_DIR}/python-example.c3d)
  set_tests_properties(python.example_synth PROPERTIES FIXTURES_SETUP python_take)
  ft_expect(python.example "Pinky +PIP angle: mean [0-9.]+ deg" ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/track_python.py
            ${CMAKE_CURRENT_BINARY_DIR}/python-example.c3d --side left -o ${CMAKE_CURRENT_BINARY_DIR}/python-example.npy)
  set_tests_properties(python.example PROPERTIES FIXTURES_REQUIRED python_take ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
endif()

# The Unity binding (bindings/unity) under Debian's Mono against libfingertrack: struct layout,
# OptiTrack plugin axes, no allocation per frame, the sample MonoBehaviour.
find_program(FT_MCS mcs)
find_program(FT_MONO mono)
if(FINGERTRACK_SANITIZE OR FINGERTRACK_SANITIZE_THREAD)
  # Mono cannot load a sanitizer-instrumented library (the sanitizer runtime must come first).
elseif(FT_MCS AND FT_MONO)
  ft_expect(unity.binding "unity binding: all checks passed" bash ${CMAKE_CURRENT_SOURCE_DIR}/unity/run_binding_test.sh ${PROJECT_SOURCE_DIR}
            $<TARGET_FILE_DIR:fingertrack_c> ${PROJECT_SOURCE_DIR}/models/default ${CMAKE_CURRENT_BINARY_DIR}/unity)
else()
  message(WARNING "no Mono (mcs, mono): the Unity binding test is not built; scripts/deps installs mono-mcs and mono-runtime")
endif()

# solve's BVH imported into Debian's Blender in background mode: bones, frames, every joint
# against the solve's C3D of the same take (tests/blender/check_bvh.py).
find_program(FT_BLENDER blender)
if(FT_BLENDER AND FINGERTRACK_PYTHON)
  set(BL ${CMAKE_CURRENT_BINARY_DIR}/blender)
  add_test(NAME blender.solve COMMAND bash -c "mkdir -p ${BL} && ${FT_BIN} synth --layout live5 --seconds 5 --seed 41 --side right -o ${BL}/t.c3d && ${FT_BIN} solve ${BL}/t.c3d -o ${BL}/s.bvh --side right && ${FT_BIN} solve ${BL}/t.c3d -o ${BL}/s.c3d --side right --points centres")
  set_tests_properties(blender.solve PROPERTIES FIXTURES_SETUP blender_take TIMEOUT ${FT_CLI_TIMEOUT})
  ft_expect(blender.bvh "blender check passed" ${FT_BLENDER} -b --factory-startup --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/check_bvh.py -- ${BL}/s.bvh ${BL}/s.c3d)
  set_tests_properties(blender.bvh PROPERTIES FIXTURES_REQUIRED blender_take ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT ${FT_CLI_TIMEOUT})
else()
  message(WARNING "no Blender (or no Python module): the BVH import test is not built; scripts/deps installs blender")
endif()

# The runtime for Windows: cross-compiled with MinGW-w64 into fingertrack.dll (nothing POSIX-only).
find_program(FT_MINGW_CXX x86_64-w64-mingw32-g++-posix)
if(FT_MINGW_CXX)
  ft_expect(runtime.windows_cross "windows cross build passed" bash ${CMAKE_CURRENT_SOURCE_DIR}/runtime/windows_cross.sh ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/windows-cross)
  set_tests_properties(runtime.windows_cross PROPERTIES TIMEOUT 900)
else()
  message(WARNING "no MinGW-w64 (x86_64-w64-mingw32-g++-posix): the Windows cross build is not tested; scripts/deps installs it")
endif()

# Install rules and the runtime-only build (tests/install_check.sh).
find_program(FT_CC NAMES cc gcc)
ft_expect(install.check "install check passed" bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/install-check ${Python_EXECUTABLE})
set_tests_properties(install.check PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
