#!/usr/bin/env bash
# mcgim: the two commands of the README, plus developer conveniences.
#   ./run.sh demo   install missing Debian packages, build (Release, -j2), build + render the default mesh
#   ./run.sh test   the same set-up, then the whole test suite through ctest
#   ./run.sh bench  the same set-up, then the benchmarks
#   ./run.sh build  set-up and build only
#   ./run.sh fuzz [SECONDS]  the libFuzzer harnesses (clang, ASan + UBSan)
set -euo pipefail
cd "$(dirname "$0")"

# The one package list of the project (Debian 12).
PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev libopenexr-dev libglm-dev libglfw3-dev libimgui-dev
  glslang-tools libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  libtinyobjloader-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libcli11-dev
  libgtest-dev libbenchmark-dev xvfb xauth
)

BUILD_DIR=${MCGIM_BUILD_DIR:-build}
JOBS=${MCGIM_JOBS:-2}

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "run.sh: installing ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

configure_and_build() {
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DMCGIM_WERROR=${MCGIM_WERROR:-ON} >/dev/null
  cmake --build "$BUILD_DIR" -j"$JOBS"
}

# Tests and the demo render on Mesa lavapipe (CPU Vulkan) unless told otherwise.
lavapipe_env() {
  local icd=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
  if [ -f "$icd" ] && [ -z "${MCGIM_KEEP_ICD:-}" ]; then
    export VK_DRIVER_FILES=$icd VK_ICD_FILENAMES=$icd
  fi
  export LP_NUM_THREADS=${LP_NUM_THREADS:-2}
}

cmd=${1:-demo}
case "$cmd" in
  demo)
    install_packages; configure_and_build; lavapipe_env
    exec "$BUILD_DIR/apps/mcgim/mcgim" demo assets/horse.ply --out-dir "$BUILD_DIR/demo"
    ;;
  test)
    install_packages; configure_and_build; lavapipe_env
    cd "$BUILD_DIR" && exec ctest --output-on-failure -j"$JOBS"
    ;;
  bench)
    install_packages; configure_and_build; lavapipe_env
    mkdir -p "$BUILD_DIR/bench-results"
    for b in "$BUILD_DIR"/bench/bench_*; do
      [ -x "$b" ] || continue
      name=$(basename "$b")
      echo "== $name" >&2
      "$b" --benchmark_out="$BUILD_DIR/bench-results/$name.json" --benchmark_out_format=json "${@:2}"
    done
    ;;
  build)
    install_packages; configure_and_build
    ;;
  fuzz)
    # ./run.sh fuzz [SECONDS]: every libFuzzer harness for SECONDS (default 600) under ASan + UBSan.
    install_packages
    seconds=${2:-600}
    cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DMCGIM_FUZZ=ON -DMCGIM_BUILD_TESTS=OFF -DMCGIM_BUILD_APPS=OFF >/dev/null
    cmake --build build-fuzz -j"$JOBS" --target fuzz_obj fuzz_ply fuzz_off fuzz_gltf fuzz_glb fuzz_exr fuzz_build
    for h in obj ply off gltf glb exr build; do
      mkdir -p "build-fuzz/corpus/$h"
      echo "== fuzz_$h for ${seconds} s" >&2
      build-fuzz/fuzz/fuzz_$h -max_total_time="$seconds" -max_len=65536 -timeout=20 -rss_limit_mb=4096 \
        -print_final_stats=1 "build-fuzz/corpus/$h" "fuzz/corpus/$h"
    done
    ;;
  *)
    echo "usage: ./run.sh demo|test|bench|build|fuzz [SECONDS]" >&2; exit 2
    ;;
esac
