#!/usr/bin/env bash
# The runtime-only library for Windows: libfingertrack's sources (the C API, the tracker, core,
# io, the kinematic hand) cross-compiled with Debian's MinGW-w64 (g++, posix threads) and linked into
# fingertrack.dll, so that nothing POSIX-only (dlfcn, mman, unistd) hides in the runtime; then
# a C program is linked against the DLL's import library with the public header (dllimport).
#   windows_cross.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src=$1; work=$2
cxx=x86_64-w64-mingw32-g++-posix; cc=x86_64-w64-mingw32-gcc-posix
rm -rf "$work"; mkdir -p "$work/inc" "$work/obj"
# Header-only dependencies, copied so that the host's /usr/include never reaches the cross compiler.
cp -r /usr/include/nlohmann "$work/inc/"
flags=(-std=c++20 -O1 -DNDEBUG -DFINGERTRACK_BUILDING "-DFT_SOURCE_DIR=\"$src\"" -I"$src/include" -I"$src/src" -isystem /usr/include/eigen3 -isystem "$work/inc"
       -Wall -Wextra -Werror -Wno-unused-parameter)
sources=("$src"/src/runtime/c_api.cpp "$src"/src/runtime/tracker.cpp "$src"/src/runtime/lagged_tracker.cpp "$src"/src/runtime/side.cpp "$src"/src/runtime/solve.cpp
         "$src"/src/core/*.cpp "$src"/src/io/*.cpp "$src"/src/sim/hand_model.cpp "$src"/src/sim/kinematic_fit.cpp "$src"/src/sim/hand_json.cpp)
# Two at a time; any failure stops the script (xargs exits non-zero).
printf '%s\n' "${sources[@]}" | xargs -P 2 -I{} sh -c '"$0" "$@" -c "{}" -o "'"$work"'/obj/$(echo "{}" | md5sum | cut -c1-8)-$(basename "{}" .cpp).o"' "$cxx" "${flags[@]}"
"$cxx" "${flags[@]}" -march=x86-64-v4 -DFINGERTRACK_AVX512_KERNELS -Wno-maybe-uninitialized -Wno-uninitialized -c "$src/src/runtime/kernels_avx512.cpp" -o "$work/obj/avx512.o"
objs=("$work"/obj/*.o)
[ ${#objs[@]} -eq $((${#sources[@]} + 1)) ] || { echo "FAILED: ${#objs[@]} objects for ${#sources[@]} sources"; exit 1; }
# -static: the C++ runtime and winpthreads inside the DLL, so that it needs only Windows' own DLLs.
"$cxx" -shared -static -o "$work/fingertrack.dll" "${objs[@]}" -Wl,--out-implib,"$work/libfingertrack.dll.a"
# Exported: the ft_* functions of the header and nothing else (FT_API is dllexport only there).
exports=$(x86_64-w64-mingw32-objdump -p "$work/fingertrack.dll" | sed -n '/Ordinal\/Name Pointer/,/^$/p' | sed -n 's/^\s*\[ *[0-9]*\] //p')
header=$(grep -o 'FT_API [^(]*(' "$src/include/fingertrack/fingertrack.h" | grep -o 'ft_[a-z_]*' | sort -u)
[ "$(echo "$exports" | sort -u)" = "$header" ] || { echo "FAILED: exports differ from the header's functions:"; diff <(echo "$exports" | sort -u) <(echo "$header"); exit 1; }
"$cc" -std=c11 -o "$work/track_c.exe" "$src/examples/track_c.c" -I"$src/include" -L"$work" -lfingertrack
imports=$(x86_64-w64-mingw32-objdump -p "$work/fingertrack.dll" | sed -n 's/^\s*DLL Name: //p' | tr '\n' ' ')
for d in $imports; do
  case "${d,,}" in kernel32.dll|msvcrt.dll|user32.dll|advapi32.dll|api-ms-win-*) ;; *) echo "FAILED: fingertrack.dll needs $d"; exit 1 ;; esac
done
echo "fingertrack.dll: $(stat -c %s "$work/fingertrack.dll") bytes, $(echo "$exports" | wc -l) ft_ exports, imports: $imports"
echo "windows cross build passed"
