cmake_minimum_required(VERSION 3.25)
project(fingertrack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# libfingertrack.so is built from the static libraries below.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(FINGERTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FINGERTRACK_BUILD_TESTS "Build the tests" ON)
option(FINGERTRACK_BUILD_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
# One instruction set for every translation unit: Eigen's alignment assumptions must agree
# across libraries. The tracker's speed depends on AVX2/FMA; x86-64-v4 or native adds AVX-512
# (faster, see docs/performance.md, but a library that only runs on such processors).
set(FINGERTRACK_ARCH "x86-64-v3" CACHE STRING "-march for all code: x86-64-v3, x86-64-v4, native (empty: the compiler's default)")
if(FINGERTRACK_ARCH)
  add_compile_options(-march=${FINGERTRACK_ARCH})
  # GCC 12 reports false (maybe-)uninitialized warnings inside Eigen 3.4's AVX-512 transposes
  # (_mm512_undefined_* in GCC's own intrinsics header); the sanitizer build keeps them on.
  if(NOT FINGERTRACK_ARCH STREQUAL "x86-64-v3" AND NOT FINGERTRACK_SANITIZE)
    add_compile_options(-Wno-maybe-uninitialized -Wno-uninitialized -Wno-array-bounds)
  endif()
endif()
if(FINGERTRACK_SANITIZE)
  # _GLIBCXX_ASSERTIONS: the standard library's bounds checks (operator[], front, back), which
  # ASan misses inside a container's capacity; it changes no ABI, so LibTorch still links.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -D_GLIBCXX_ASSERTIONS)
  add_link_options(-fsanitize=address,undefined)
endif()
# The tsan preset: ThreadSanitizer for the runtime's tests (trackers of several threads on one
# shared model; the C API's threads). test_runtime links no LibTorch, so nothing uninstrumented runs.
option(FINGERTRACK_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
if(FINGERTRACK_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# The fuzz preset (clang, libFuzzer + ASan/UBSan) builds the readers and the NatNet decoders
# with coverage instrumentation and one libFuzzer target per reader (scripts/fuzz runs them).
option(FINGERTRACK_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
if(FINGERTRACK_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)

# core: geometry, topology, takes. Eigen only.
add_library(ft_core
  src/core/topology.cpp
  src/core/take.cpp
  src/core/rigid.cpp
  src/core/error.cpp
  src/core/input.cpp
  src/core/features.cpp
  src/core/stats.cpp
  src/core/mlp.cpp
  src/core/assignment.cpp
  src/core/labelling.cpp
  src/core/label_filter.cpp
  src/core/alive_tracks.cpp
  src/core/joint_frames.cpp)
target_include_directories(ft_core PUBLIC include PRIVATE src)
target_link_libraries(ft_core PUBLIC Eigen3::Eigen)

# io: recording formats.
add_library(ft_io
  src/io/c3d.cpp
  src/io/motive_csv.cpp
  src/io/qualisys_tsv.cpp
  src/io/bvh.cpp
  src/io/bvh_hand.cpp
  src/io/text.cpp
  src/io/formats.cpp
  src/io/truth.cpp
  src/io/bundle.cpp
  src/io/json_field.cpp)
target_include_directories(ft_io PUBLIC include PRIVATE src)
target_compile_definitions(ft_io PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ft_io PUBLIC ft_core PRIVATE nlohmann_json::nlohmann_json)

# The NatNet wire format and frame sequencing alone (fuzzed on their own; live builds on them).
add_library(ft_live_proto src/live/natnet.cpp src/live/sequencer.cpp)
target_include_directories(ft_live_proto PUBLIC include)

set(FT_FUZZ_TARGETS natnet c3d motive_csv qualisys_tsv bvh bundle calibration)
if(FINGERTRACK_FUZZ)
  foreach(t ${FT_FUZZ_TARGETS})
    add_executable(fuzz_${t} tests/fuzz/fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${t} PRIVATE ft_io ft_core ft_live_proto nlohmann_json::nlohmann_json)
  endforeach()
  return()
endif()

# runtime: the real-time tracker (Eigen and the bundle's JSON only, never LibTorch).
add_library(ft_runtime STATIC src/runtime/tracker.cpp src/runtime/lagged_tracker.cpp src/runtime/side.cpp src/runtime/solve.cpp src/runtime/kernels_avx512.cpp)
# The batch kernels in AVX-512 whatever FINGERTRACK_ARCH says, chosen at run time by CPUID, so
# that the portable build solves takes at AVX-512 speed where the CPU has it.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/runtime/kernels_avx512.cpp PROPERTIES
    # GCC 12's own AVX-512 headers trip its maybe-uninitialized check (_mm512_undefined_ps).
    COMPILE_OPTIONS "-march=x86-64-v4;-Wno-maybe-uninitialized;-Wno-uninitialized"
    COMPILE_DEFINITIONS FINGERTRACK_AVX512_KERNELS)
endif()
target_include_directories(ft_runtime PUBLIC include PRIVATE src)
target_link_libraries(ft_runtime PUBLIC ft_core ft_io)
# The kinematic hand (the simulator's, which adapt fits to a person) and the fit of predicted
# joints onto it: shared by the simulator and the C API, Eigen and nlohmann-json only.
add_library(ft_hand STATIC src/sim/hand_model.cpp src/sim/kinematic_fit.cpp src/sim/hand_json.cpp)
target_include_directories(ft_hand PUBLIC include PRIVATE src)
target_link_libraries(ft_hand PUBLIC ft_core PRIVATE ft_io nlohmann_json::nlohmann_json)
# The C API for engines: only the ft_* symbols are exported.
add_library(fingertrack_c SHARED src/runtime/c_api.cpp)
set_target_properties(fingertrack_c PROPERTIES OUTPUT_NAME fingertrack CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(fingertrack_c PUBLIC include)
target_compile_definitions(fingertrack_c PRIVATE FINGERTRACK_BUILDING)  # dllexport on Windows; consumers get dllimport
target_link_libraries(fingertrack_c PRIVATE ft_runtime ft_hand nlohmann_json::nlohmann_json -Wl,--exclude-libs,ALL)

# Installed: the library, its header, the default model (found from the library's own place:
# PREFIX/share/fingertrack beside PREFIX/lib); the full build adds the CLI, the viewer and the
# Python module below.
include(GNUInstallDirs)
install(TARGETS fingertrack_c LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/fingertrack/fingertrack.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fingertrack)
install(FILES models/default/model.json models/default/labeller.onnx models/default/pose.onnx models/default/centres.onnx
        DESTINATION ${CMAKE_INSTALL_DATADIR}/fingertrack/models/default)

# Game engines and Windows: libfingertrack and the C example alone, with Eigen and
# nlohmann-json only (no LibTorch, Boost, liblo, Cairo, CLI11, Chromium).
option(FINGERTRACK_RUNTIME_ONLY "Build only libfingertrack (the C API): Eigen and nlohmann-json" OFF)
if(FINGERTRACK_RUNTIME_ONLY)
  add_subdirectory(examples)
  return()
endif()



find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# sim: hand model, motion, markers.
add_library(ft_sim
  src/sim/poses.cpp
  src/sim/grasps.cpp
  src/sim/motion.cpp
  src/sim/calibration.cpp
  src/sim/hand_fit.cpp
  src/sim/perturb.cpp
  src/sim/markers.cpp
  src/sim/bvh_export.cpp)
target_include_directories(ft_sim PUBLIC include PRIVATE src)
target_link_libraries(ft_sim PUBLIC ft_hand ft_core ft_io PRIVATE nlohmann_json::nlohmann_json)

# live: NatNet client and replay server, OSC (liblo), HTTP/WebSocket (Boost.Beast), the serve loop.
# The hand fitted to a take's tips over its motion (calibrate --from-motion, adapt, Python):
# the simulator's hand and the tracker that labels a cloud.
add_library(ft_motion_fit STATIC src/sim/motion_fit.cpp)
target_include_directories(ft_motion_fit PUBLIC include PRIVATE src)
target_link_libraries(ft_motion_fit PUBLIC ft_sim ft_runtime PRIVATE nlohmann_json::nlohmann_json)

find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
add_library(ft_live
  src/live/natnet_net.cpp
  src/live/osc.cpp
  src/live/web.cpp
  src/live/adapt_switch.cpp
  src/live/service.cpp)
target_include_directories(ft_live PUBLIC include PRIVATE src)
target_link_libraries(ft_live PUBLIC ft_live_proto ft_runtime ft_io PRIVATE Boost::boost Threads::Threads PkgConfig::LIBLO nlohmann_json::nlohmann_json)

# render: pictures for docs (Cairo).
add_library(ft_render src/render/render.cpp)
target_include_directories(ft_render PUBLIC include PRIVATE src)
target_link_libraries(ft_render PUBLIC ft_sim PRIVATE PkgConfig::CAIRO)

# train: datasets, networks (LibTorch, the only library that links it), evaluation, export.
find_package(Torch REQUIRED)
find_package(ONNX REQUIRED)
find_package(Protobuf REQUIRED)
add_library(ft_torch STATIC src/train/torch_trainer.cpp)
target_include_directories(ft_torch PUBLIC include)
target_link_libraries(ft_torch PUBLIC Eigen3::Eigen PRIVATE ${TORCH_LIBRARIES})
# LibTorch's headers warn a lot under -Wpedantic; they are not ours.
target_compile_options(ft_torch PRIVATE -Wno-pedantic -Wno-unused-parameter)
add_library(ft_train
  src/train/dataset.cpp
  src/train/evaluate.cpp
  src/train/pipeline.cpp
  src/train/onnx_export.cpp
  src/train/sweep.cpp
  src/train/adapt.cpp
  src/train/offline_label.cpp
  src/train/reference_label.cpp
  src/train/label_audit.cpp)
target_include_directories(ft_train PUBLIC include PRIVATE src)
target_link_libraries(ft_train PUBLIC ft_io ft_sim ft_core ft_runtime ft_torch PRIVATE nlohmann_json::nlohmann_json onnx onnx_proto protobuf::libprotobuf)

add_executable(fingertrack
  apps/fingertrack/main.cpp
  apps/fingertrack/cmd_synth.cpp
  apps/fingertrack/cmd_info.cpp
  apps/fingertrack/cmd_perturb.cpp
  apps/fingertrack/cmd_render.cpp
  apps/fingertrack/cmd_stats.cpp
  apps/fingertrack/cmd_train.cpp
  apps/fingertrack/cmd_eval.cpp
  apps/fingertrack/cmd_sweep.cpp
  apps/fingertrack/train_common.cpp
  apps/fingertrack/cmd_label.cpp
  apps/fingertrack/cmd_solve.cpp
  apps/fingertrack/cmd_adapt.cpp
  apps/fingertrack/take_setup.cpp
  apps/fingertrack/motion_fit.cpp
  apps/fingertrack/cmd_calibrate.cpp
  apps/fingertrack/cmd_replay.cpp
  apps/fingertrack/cmd_serve.cpp
  apps/fingertrack/cmd_discover.cpp)
target_compile_definitions(fingertrack PRIVATE FT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(fingertrack PRIVATE ft_live ft_runtime ft_train ft_motion_fit ft_sim ft_io ft_render CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS fingertrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The built viewer only (scripts/build-web), never its sources or node_modules.
install(FILES web/index.html DESTINATION ${CMAKE_INSTALL_DATADIR}/fingertrack/web)
install(DIRECTORY web/dist/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fingertrack/web/dist OPTIONAL FILES_MATCHING PATTERN "*.js" PATTERN "*.css")

add_subdirectory(examples)

# The Python module (pybind11 from Debian): build/<preset>/python/fingertrack*.so, imported
# with PYTHONPATH=build/<preset>/python.
# (Not in the sanitizer build: an ASan module cannot be imported into an uninstrumented python3.)
if(FINGERTRACK_SANITIZE)
  set(ft_python_default OFF)
else()
  set(ft_python_default ON)
endif()
option(FINGERTRACK_PYTHON "Build the Python module (needs pybind11-dev, python3-dev)" ${ft_python_default})
if(FINGERTRACK_PYTHON)
  # Debian's python3 (its numpy is the one scripts/deps installs), not whatever python3 a
  # version manager puts first on PATH.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(fingertrack_py python/fingertrack_module.cpp)
  set_target_properties(fingertrack_py PROPERTIES OUTPUT_NAME fingertrack LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(fingertrack_py PRIVATE ft_runtime ft_motion_fit ft_hand ft_io)
  install(TARGETS fingertrack_py LIBRARY DESTINATION lib/python3/dist-packages)
endif()

if(FINGERTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FINGERTRACK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
