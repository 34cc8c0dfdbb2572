#!/usr/bin/env bash
# mcgim: the two commands of the README, plus developer conveniences.
#   ./run.sh demo   install missing Debian packages, build (Release, -j2), build + render the default mesh
#   ./run.sh test   the same set-up, then the whole test suite through ctest
#   ./run.sh bench  the same set-up, then the benchmarks
#   ./run.sh build  set-up and build only
#   ./run.sh fuzz [SECONDS] [RUNS]  the libFuzzer harnesses (clang, ASan + UBSan), one after the other
#   ./run.sh fuzz-smoke [SECONDS]   each harness for a few seconds (CI)
#   ./run.sh lint   clang-format (.clang-format) and function lengths over the tracked sources (CI)
#   ./run.sh results [DIR]  every command docs/results.md reports (JSON in DIR), then docs/results.md from it
set -euo pipefail
cd "$(dirname "$0")"

# The one package list of the project (Debian 12).
PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev libopenexr-dev libglm-dev libglfw3-dev libimgui-dev
  glslang-tools libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  libtinyobjloader-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libcli11-dev
  libzstd-dev zlib1g-dev libtbb-dev
  draco libdraco-dev gnuplot-nox  # mcgim bench compress: Draco beside .mcz, its plot
  libmeshoptimizer-dev  # mcgim bench lod: meshopt_simplify beside every level
  libgtest-dev libbenchmark-dev xvfb xauth
  dpkg-dev  # cpack -G DEB: dpkg-shlibdeps
  pybind11-dev python3-dev python3-numpy python3-pytest python3-venv  # the Python module, its tests
  clang libclang-rt-14-dev  # libFuzzer + its ASan/UBSan runtimes (./run.sh fuzz); gcc brings its own (asan)
  clang-format universal-ctags  # ./run.sh lint
)

# ./run.sh lint: no function longer than this many lines (tools/function_lengths.sh).
MAX_FUNCTION_LINES=80

# Commands some machines have from elsewhere (NodeSource's nodejs conflicts with Debian's npm): their Debian
# packages are installed only where the command is missing. node + npm run the Khronos glTF validator.
COMMAND_PACKAGES=(node:nodejs npm:npm)
# The Khronos glTF validator (npm package), installed once outside the tests; Export.GltfPassesKhronosValidator
# runs it, and fails under CI (CI=true) where it is missing.
GLTF_VALIDATOR_VERSION=2.0.0-dev.3.10
export MCGIM_GLTF_VALIDATOR_DIR=${MCGIM_GLTF_VALIDATOR_DIR:-$PWD/.cache/gltf-validator}

BUILD_DIR=${MCGIM_BUILD_DIR:-build}
JOBS=${MCGIM_JOBS:-2}

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  for cp in "${COMMAND_PACKAGES[@]}"; do
    command -v "${cp%%:*}" >/dev/null 2>&1 || missing+=("${cp#*:}")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "run.sh: installing ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

install_gltf_validator() {
  local dir=$MCGIM_GLTF_VALIDATOR_DIR
  grep -qs "\"version\": \"$GLTF_VALIDATOR_VERSION\"" "$dir/node_modules/gltf-validator/package.json" && return 0
  mkdir -p "$dir"
  local try
  for try in 1 2 3; do
    npm install --silent --no-audit --no-fund --prefix "$dir" "gltf-validator@$GLTF_VALIDATOR_VERSION" \
      >"$dir/install.log" 2>&1 && return 0
    sleep $((try * 5))
  done
  echo "run.sh: npm could not install gltf-validator@$GLTF_VALIDATOR_VERSION (see $dir/install.log)" >&2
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

FUZZ_HARNESSES=(obj ply off gltf glb exr mcz build)
# Tests the CI's ASan run leaves out (ctest -E regex): each took over ~20 s under ASan (measured on the shared
# 2-core machine), and Release runs them anyway. MCGIM_ASAN_FULL=1 ./run.sh asan runs everything.
ASAN_EXCLUDE='^Robust\.(EveryAsset|Stress|ChartsSampledAcross|OpenComponents|MeshHolesOfOneFace)|^SampleZipper\.(ProceduralMeshes|Bunny|HorseIs)|^ParametrizeAssets\.Horse'
ASAN_EXCLUDE+='|^Metrics\.PerturbedHorse|^Pack\.(IsDeterministic|SpotLayout|HorseAt64K|ChartGrowth)|^Chartify\.EveryChartIsADiskOnAssets'
ASAN_EXCLUDE+='|^Optimize\.(NoisyTorus|MeshBoundary|HorseRefit|FandiskRefit)|^SampleZipper\.ZipperingKeepsTheHorse'
ASAN_EXCLUDE+='|^Assets/ChartCounts\.|^Assets/EveryAsset\.|^Levels/EveryAsset\.'
# Tests that create a Vulkan device (run without leak detection, see asan).
ASAN_VULKAN='^(EngineTest|RobustVulkan|ViewerWindow|Viewer|SceneGpu|Texture[A-Za-z]*Gpu)\.'

# Seconds one input may take before libFuzzer calls it a hang: a tiny mesh through the whole builder takes up
# to ~10 s under ASan + UBSan (the seed tetrahedron 5 s), a file through a loader milliseconds.
fuzz_timeout() { [ "$1" = build ] && echo 120 || echo 20; }
build_fuzzers() {
  cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DMCGIM_FUZZ=ON -DMCGIM_BUILD_TESTS=OFF -DMCGIM_BUILD_APPS=OFF >/dev/null
  cmake --build build-fuzz -j"$JOBS" --target "${FUZZ_HARNESSES[@]/#/fuzz_}"
}

cmd=${1:-demo}
case "$cmd" in
  demo)
    install_packages; configure_and_build; lavapipe_env
    # The horse's up axis is +Z: seen standing, three-quarters front.
    exec "$BUILD_DIR/apps/mcgim/mcgim" demo assets/horse.ply --up +z --view 135,15 --out-dir "$BUILD_DIR/demo"
    ;;
  test)
    install_packages; install_gltf_validator; configure_and_build; lavapipe_env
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
  results)
    # tools/collect_results.sh (over an hour on 2 cores: each figure is measured), then tools/results.py.
    install_packages; configure_and_build; lavapipe_env
    dir=${2:-$BUILD_DIR/results}
    tools/collect_results.sh "$dir"
    /usr/bin/python3 tools/results.py "$dir" -o docs/results.md --readme README.md
    ;;
  asan)
    # ./run.sh asan [CTEST_ARGS...]: the tests built with ASan + UBSan (gcc, assertions on) in build-asan; undefined
    # behaviour aborts. Vulkan tests run without leak detection: Mesa and the Vulkan loader leak from libraries
    # they dlclose, which LeakSanitizer can only report as "<unknown module>" (other driver leaks: .ci/lsan.supp).
    # CI (default): no apps (so no CLI/viewer tests), and not the tests in ASAN_EXCLUDE. MCGIM_ASAN_FULL=1: all.
    install_packages; install_gltf_validator
    full=${MCGIM_ASAN_FULL:-0}
    cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" \
      -DMCGIM_SANITIZE=ON -DMCGIM_WERROR=${MCGIM_WERROR:-ON} -DMCGIM_BUILD_APPS=$([ "$full" = 1 ] && echo ON || echo OFF) \
      -DMCGIM_BUILD_PYTHON=OFF \
      >/dev/null
    mapfile -t test_targets < <(cmake --build build-asan --target help | sed -n 's/^\.\.\. \(test_[a-z_0-9]*\).*/\1/p')
    cmake --build build-asan -j"$JOBS" --target "${test_targets[@]}"
    lavapipe_env
    export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/.ci/lsan.supp:print_suppressions=0}
    exclude=$([ "$full" = 1 ] && echo '^$' || echo "$ASAN_EXCLUDE")
    cd build-asan
    rc=0
    ASAN_OPTIONS=$ASAN_OPTIONS:detect_leaks=1 ctest --output-on-failure -j"$JOBS" -E "$exclude|$ASAN_VULKAN" "${@:2}" || rc=1
    ASAN_OPTIONS=$ASAN_OPTIONS:detect_leaks=0 ctest --output-on-failure -j"$JOBS" -R "$ASAN_VULKAN" -E "$exclude" "${@:2}" || rc=1
    exit $rc
    ;;
  fuzz)
    # ./run.sh fuzz [SECONDS] [RUNS]: every libFuzzer harness, one at a time at low priority, under ASan + UBSan,
    # until SECONDS (default 600) or RUNS executions (default 1000000), whichever comes first. New inputs go to
    # build-fuzz/corpus/<name>, crashing inputs to build-fuzz/artifacts/, logs to build-fuzz/logs/.
    install_packages
    seconds=${2:-600}
    runs=${3:-1000000}
    build_fuzzers
    mkdir -p build-fuzz/artifacts build-fuzz/logs
    failed=0
    for h in "${FUZZ_HARNESSES[@]}"; do
      mkdir -p "build-fuzz/corpus/$h"
      echo "== fuzz_$h for ${seconds} s or ${runs} runs" >&2
      nice -n 19 build-fuzz/fuzz/fuzz_$h -max_total_time="$seconds" -runs="$runs" -max_len=65536 -timeout="$(fuzz_timeout "$h")" \
        -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$h-" \
        "build-fuzz/corpus/$h" "fuzz/corpus/$h" 2>&1 | tee "build-fuzz/logs/fuzz_$h.log" | grep -E "^(#[0-9]+ +DONE|stat::|==|SUMMARY)" >&2 \
        || true
      [ "${PIPESTATUS[0]}" -eq 0 ] || { echo "run.sh: fuzz_$h failed (see build-fuzz/logs/fuzz_$h.log)" >&2; failed=1; }
    done
    exit $failed
    ;;
  fuzz-smoke)
    # CI: each harness a few seconds (default 5) from the seed corpora plus the regression inputs, nothing kept.
    install_packages
    seconds=${2:-5}
    build_fuzzers
    for h in "${FUZZ_HARNESSES[@]}"; do
      echo "== fuzz_$h smoke, ${seconds} s" >&2
      scratch=$(mktemp -d)
      dirs=("$scratch" "fuzz/corpus/$h")
      [ -d "fuzz/regressions/$h" ] && dirs+=("fuzz/regressions/$h")
      build-fuzz/fuzz/fuzz_$h -max_total_time="$seconds" -max_len=65536 -timeout="$(fuzz_timeout "$h")" -rss_limit_mb=4096 \
        -artifact_prefix="$scratch/" "${dirs[@]}" >"$scratch/log" 2>&1 \
        || { tail -40 "$scratch/log" >&2; echo "run.sh: fuzz_$h smoke run failed" >&2; exit 1; }
      rm -rf "$scratch"
    done
    ;;
  lint)
    install_packages
    git ls-files -z '*.cpp' '*.h' | xargs -0 clang-format --dry-run -Werror
    tools/function_lengths.sh --max "$MAX_FUNCTION_LINES"
    ;;
  *)
    echo "usage: ./run.sh demo|test|bench|build|asan|lint|fuzz [SECONDS] [RUNS]|fuzz-smoke [SECONDS]" >&2; exit 2
    ;;
esac
