#!/usr/bin/env bash
# Compiles the Unity binding, its sample and tests/unity/test_binding.cs with Mono's C#
# compiler (a stub UnityEngine) and runs them against a libfingertrack.
#   run_binding_test.sh SOURCE_DIR LIB_DIR MODEL_DIR WORK_DIR
set -euo pipefail
src=$1; libdir=$2; model=$3; work=$4
pkg=$src/bindings/unity/com.fingertrack.hand
mkdir -p "$work"
mcs -nologo -unsafe -warnaserror -out:"$work/test_binding.exe" \
  "$src/tests/unity/UnityEngineStub.cs" "$pkg/Runtime/Fingertrack.cs" "$pkg/Samples~/HandSpheres/HandSpheres.cs" "$src/tests/unity/test_binding.cs"
LD_LIBRARY_PATH="$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" mono "$work/test_binding.exe" "$model"
