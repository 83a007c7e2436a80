#!/usr/bin/env bash
# The installed project and the runtime-only build, as a game-engine developer and a Python user
# get them:
#   1. a runtime-only configure (Eigen and nlohmann-json only) builds libfingertrack, installs it,
#      and a C program compiled against the installed header and library finds the installed
#      default model by itself (no source tree, no FINGERTRACK_MODEL) and tracks;
#   2. the full build installed: the CLI finds its model and viewer under PREFIX/share, the
#      Python module imports from PREFIX/lib/python3/dist-packages and finds the same model.
#   install_check.sh SOURCE_DIR FULL_BUILD_DIR WORK_DIR PYTHON
set -euo pipefail
src=$1; full=$2; work=$3; py=${4:-python3}
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work"; mkdir -p "$work"
unset FINGERTRACK_MODEL
# 1. Runtime only.
cmake -S "$src" -B "$work/rt" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFINGERTRACK_RUNTIME_ONLY=ON -DFINGERTRACK_PYTHON=OFF > "$work/rt-configure.txt" \
  || { cat "$work/rt-configure.txt"; fail "runtime-only configure"; }
grep -qi "torch\|boost\|liblo\|cairo" "$work/rt/CMakeCache.txt" && fail "the runtime-only build looked for a heavy dependency: $(grep -i 'torch\|boost\|liblo\|cairo' "$work/rt/CMakeCache.txt" | head -3)"
cmake --build "$work/rt" -j2 > "$work/rt-build.txt" || { tail -30 "$work/rt-build.txt"; fail "runtime-only build"; }
cmake --install "$work/rt" --prefix "$work/rt-prefix" > /dev/null
lib=$(ls "$work"/rt-prefix/lib*/libfingertrack.so* 2>/dev/null | head -1 || true)
[ -n "$lib" ] || lib=$(ls "$work"/rt-prefix/lib/*/libfingertrack.so* | head -1)
libdir=$(dirname "$lib")
[ -f "$work/rt-prefix/include/fingertrack/fingertrack.h" ] || fail "no installed header"
[ -f "$work/rt-prefix/share/fingertrack/models/default/model.json" ] || fail "no installed default model"
if ldd "$lib" | grep -qi "torch\|boost\|lo\.so\|cairo"; then fail "libfingertrack links a heavy dependency: $(ldd "$lib")"; fi
cc -o "$work/track_c" "$src/examples/track_c.c" -I "$work/rt-prefix/include" -L "$libdir" -lfingertrack
(cd "$work" && LD_LIBRARY_PATH="$libdir" ./track_c > track_c.txt) || { cat "$work/track_c.txt"; fail "the C example against the installed library"; }
grep -q "Pinky_Tip" "$work/track_c.txt" || fail "the C example printed no joints: $(cat "$work/track_c.txt")"
echo "runtime-only: built, installed, a C program tracked with the installed default model"
# The Unity binding against the runtime-only library, as a game engine loads it.
if command -v mcs > /dev/null && command -v mono > /dev/null; then
  bash "$src/tests/unity/run_binding_test.sh" "$src" "$libdir" "$work/rt-prefix/share/fingertrack/models/default" "$work/unity" > "$work/unity.txt" \
    || { cat "$work/unity.txt"; fail "the Unity binding against the runtime-only library"; }
  echo "runtime-only: the Unity binding (Mono) tracked with the installed library and model"
else
  fail "no Mono (mcs, mono) to check the Unity binding: scripts/deps installs mono-mcs and mono-runtime"
fi
# 2. The full build, installed.
cmake --install "$full" --prefix "$work/prefix" > /dev/null
[ -x "$work/prefix/bin/fingertrack" ] || fail "no installed CLI"
[ ! -e "$work/prefix/share/fingertrack/web/package.json" ] || fail "the viewer's package.json was installed"
(cd "$work" && "$work/prefix/bin/fingertrack" synth --layout live5 --seconds 2 --seed 3 --side right -o t.c3d > /dev/null \
  && "$work/prefix/bin/fingertrack" solve t.c3d -o s.c3d --side right > solve.txt) || fail "the installed CLI: $(cat "$work/solve.txt")"
grep -aq "model $work/prefix/share/fingertrack/models/default" "$work/s.c3d" || fail "the installed CLI did not use the installed model: $(grep -ao "fingertrack solve, model [^ ]*" "$work/s.c3d" | head -1)"
if [ -f "$full/python/"fingertrack*.so ] || ls "$full"/python/fingertrack*.so > /dev/null 2>&1; then
  out=$(cd "$work" && PYTHONPATH="$work/prefix/lib/python3/dist-packages" "$py" -c "import fingertrack as ft; print(ft.default_model_dir()); ft.Tracker()")
  [ "$out" = "$work/prefix/share/fingertrack/models/default" ] || fail "the installed Python module's model: $out"
  echo "installed: the CLI and the Python module use PREFIX/share/fingertrack"
else
  echo "installed: the CLI uses PREFIX/share/fingertrack (no Python module in this build)"
fi
echo "install check passed"
