#!/usr/bin/env bash
# Installs this build into a scratch prefix, then configures, builds and runs a
# separate CMake project that uses find_package(fpr) and links fpr::model.
set -euo pipefail
build_dir=$1
source_dir=$2
cxx_flags=${3:-}          # the build's own flags (sanitizers must match to link)
linker_flags=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$source_dir/tests/package/consumer" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_FLAGS="$cxx_flags" -DCMAKE_EXE_LINKER_FLAGS="$linker_flags" >/dev/null
cmake --build "$work/build" >/dev/null
"$work/build/consumer" "$work/prefix/share/fpr/robots/ls2n-fpr.yaml"
