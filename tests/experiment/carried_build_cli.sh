#!/usr/bin/env bash
# tools/gpu/carried_build.sh: a packed build is used only when it was built from the same sources
# and its programs run; the sources' hash follows the C++ and CMake files and nothing else.
# Usage: carried_build_cli.sh SOURCE_DIR BUILD_DIR
set -u
source_dir="$1"; build="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
export TMPDIR=$tmp  # where carried_build_usable unpacks the dependencies, if the checkout has them
fail() { echo "FAIL: $*"; exit 1; }
cd "$source_dir" || fail "no $source_dir"
source tools/gpu/carried_build.sh

mkdir -p "$tmp/build/train" "$tmp/build/tools" "$tmp/bin"
for program in "${carried_programs[@]}"; do cp "$build/$program" "$tmp/build/$program" || fail "no $build/$program"; done
pack_carried_build "$tmp/build" "$tmp/bin.tar.xz" || fail "packing a complete build failed"
tar -C "$tmp/bin" -xJf "$tmp/bin.tar.xz" || fail "the archive does not unpack"
[ "$(cat "$tmp/bin/source.sha256")" = "$(source_hash)" ] || fail "the archive's hash is not the sources'"
[ "${#carried_programs[@]}" = 3 ] || fail "expected three programs"
carried_build_usable "$tmp/bin" || fail "a build of these sources that runs was refused"

cp -r "$tmp/bin" "$tmp/other" && echo 0000 >"$tmp/other/source.sha256"
carried_build_usable "$tmp/other" && fail "a build of other sources was used"
cp -r "$tmp/bin" "$tmp/broken" && printf '#!/bin/sh\nexit 127\n' >"$tmp/broken/tools/sfvo_synth"
carried_build_usable "$tmp/broken" && fail "a build whose sfvo_synth does not run was used"
rm "$tmp/build/tools/sfvo_strip_checkpoint"
pack_carried_build "$tmp/build" "$tmp/incomplete.tar.xz" && fail "a build without sfvo_strip_checkpoint was packed"

# The hash, on a small tree of its own: a source or CMake file changes it, a script or doc does not.
mkdir -p "$tmp/tree/sfvo/core" "$tmp/tree/train" "$tmp/tree/tools/gpu" "$tmp/tree/cmake"
echo 'int f();' >"$tmp/tree/sfvo/core/f.h"; echo 'int f() { return 1; }' >"$tmp/tree/sfvo/core/f.cpp"
echo 'project(x)' >"$tmp/tree/CMakeLists.txt"; echo 'set(A 1)' >"$tmp/tree/cmake/a.cmake"
echo 'echo' >"$tmp/tree/tools/gpu/run.sh"; touch "$tmp/tree/train/README.md"
cd "$tmp/tree"
first=$(source_hash)
[ "${#first}" = 64 ] || fail "hash '$first' is not a sha256"
echo 'echo again' >tools/gpu/run.sh; echo words >train/README.md
[ "$(source_hash)" = "$first" ] || fail "a script or a README changed the hash"
echo 'int f() { return 2; }' >sfvo/core/f.cpp
second=$(source_hash)
[ "$second" != "$first" ] || fail "a changed .cpp kept the hash"
echo 'set(A 2)' >cmake/a.cmake
[ "$(source_hash)" != "$second" ] || fail "a changed .cmake kept the hash"
echo "carried_build_cli: ok"
