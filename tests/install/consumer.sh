#!/usr/bin/env bash
# consumer.sh MODE BUILD_DIR SOURCE_DIR WORK_DIR: another project (examples/consumer) built against mcgim and run
# on the teapot with the validation layers on; exits nonzero on the first failure.
#   install       cmake --install BUILD_DIR into WORK_DIR/prefix, find_package(mcgim) from there, and the
#                 installed mcgim command reads what the consumer wrote
#   subdirectory  add_subdirectory(SOURCE_DIR): only the libraries build (no apps, no tests)
#   deb           cpack -G DEB in BUILD_DIR's configuration, the package unpacked into WORK_DIR/root, its
#                 dependencies declared, find_package(mcgim) from root/usr and its mcgim command
set -euo pipefail
mode=$1 build=$(realpath "$2") source=$(realpath "$3") work=$4
rm -rf "$work" && mkdir -p "$work" && work=$(realpath "$work")
consumer=$source/examples/consumer
fail() { echo "consumer.sh $mode: $*" >&2; exit 1; }

# Configures and builds the consumer in WORK_DIR/consumer with the given cmake arguments, then runs it.
build_and_run() {
  cmake -S "$consumer" -B "$work/consumer" "$@" >"$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "configure"; }
  cmake --build "$work/consumer" -j2 >"$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build"; }
  VK_INSTANCE_LAYERS=VK_LAYER_KHRONOS_validation "$work/consumer/consumer" "$source/assets/teapot.obj" \
    "$work/teapot.exr" "$work/teapot.png"
  [ -s "$work/teapot.exr" ] && [ -s "$work/teapot.png" ] || fail "the consumer wrote no MCGIM or no picture"
}

# The installed command under PREFIX runs and reads the consumer's MCGIM.
check_command() {
  "$1/bin/mcgim" --help >/dev/null || fail "$1/bin/mcgim --help"
  "$1/bin/mcgim" info "$work/teapot.exr" | grep -q "^dimensions" || fail "$1/bin/mcgim info cannot read the MCGIM"
  [ -x "$1/bin/mcgim-draco-decode" ] || fail "no mcgim-draco-decode beside mcgim"
}

case "$mode" in
  install)
    cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" || fail "cmake --install"
    [ -f "$work/prefix/include/mcgim/build.h" ] || fail "no include/mcgim/build.h"
    build_and_run -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release
    check_command "$work/prefix"
    ;;
  subdirectory)
    build_and_run -DMCGIM_SOURCE_DIR="$source"
    if find "$work/consumer/mcgim" -type f -executable -name 'test_*' -o -type f -name mcgim | grep -q .; then
      fail "a subproject built the apps or the tests"
    fi
    ;;
  deb)
    (cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack"; }
    deb=$(ls "$work"/mcgim_*.deb) || fail "cpack made no .deb"
    depends=$(dpkg-deb -f "$deb" Depends)
    for d in libvulkan-dev libopenexr-dev libeigen3-dev libc6; do
      [[ $depends == *"$d"* ]] || fail "Depends lacks $d: $depends"
    done
    dpkg-deb -x "$deb" "$work/root"
    [ -f "$work/root/usr/lib/cmake/mcgim/mcgimConfig.cmake" ] || fail "no /usr/lib/cmake/mcgim/mcgimConfig.cmake"
    build_and_run -DCMAKE_PREFIX_PATH="$work/root/usr" -DCMAKE_BUILD_TYPE=Release
    check_command "$work/root/usr"
    ;;
  *) fail "unknown mode" ;;
esac
echo "consumer.sh $mode: ok"
