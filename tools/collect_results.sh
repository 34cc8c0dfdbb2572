#!/usr/bin/env bash
# tools/collect_results.sh OUT_DIR [STEP...]: runs the commands docs/results.md reports (every step, or the named
# ones), from the repository root. Step NAME writes its JSON to OUT_DIR/NAME.json (stdout), its stderr to
# NAME.log, and NAME.run.json: the command line, its wall time, exit code, commit and date. OUT_DIR/machine.json
# records the machine. tools/results.py OUT_DIR turns them into docs/results.md; `./run.sh results` runs both.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:?usage: tools/collect_results.sh OUT_DIR [STEP...]}
shift
BUILD_DIR=${MCGIM_BUILD_DIR:-build}
M=$BUILD_DIR/apps/mcgim/mcgim
[ -x "$M" ] || { echo "collect_results.sh: $M: not built" >&2; exit 2; }
mkdir -p "$OUT/gbench"
OUT=$(cd "$OUT" && pwd)
WANTED=("$@")

# The commit the measured programs were built from; "(modified)" when their sources differ from it.
commit=$(git rev-parse --short HEAD 2>/dev/null || echo "unknown")
sources=(CMakeLists.txt cmake apps builder engine shaders bench testing)
[ -z "$(git status --porcelain --untracked-files=no -- "${sources[@]}" 2>/dev/null)" ] || commit="$commit (modified)"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
mem_kib=$(sed -n 's/^MemTotal: *\([0-9]*\) kB/\1/p' /proc/meminfo)
cat >"$OUT/machine.json" <<JSON
{"cores": $(nproc), "cpu": "$cpu", "memory_gib": $(((mem_kib + 524288) / 1048576)), "kernel": "$(uname -r)"}
JSON

# wanted NAME...: whether one of the steps is to run (every step when none is named).
wanted() {
  [ ${#WANTED[@]} -eq 0 ] && return 0
  local name
  for name in "$@"; do [[ " ${WANTED[*]} " == *" $name "* ]] && return 0; done
  return 1
}
# prepare WHAT COMMAND...: a step's input; a failure is reported, and the step then fails on its own.
prepare() {
  local what=$1
  shift
  "$@" >>"$OUT/prepare.log" 2>&1 || echo "collect_results.sh: preparing $what failed, see $OUT/prepare.log" >&2
}

# step NAME COMMAND...: runs COMMAND if NAME is wanted.
step() {
  local name=$1
  shift
  wanted "$name" || return 0
  echo "== $name: $*" >&2
  local start end rc=0
  start=$(date +%s.%N)
  "$@" >"$OUT/$name.json" 2>"$OUT/$name.log" || rc=$?
  end=$(date +%s.%N)
  python3 -c 'import json,sys; print(json.dumps({"seconds": float(sys.argv[1]), "exit_code": int(sys.argv[2]),
      "commit": sys.argv[3], "date": sys.argv[4], "command": sys.argv[5:]}))' \
    "$(echo "$end - $start" | bc)" "$rc" "$commit" "$(date -u +%Y-%m-%d)" "$@" >"$OUT/$name.run.json"
  [ $rc = 0 ] || echo "collect_results.sh: $name failed (exit $rc), see $OUT/$name.log" >&2
}

A=assets
ASSETS=($A/horse.ply $A/cow.ply $A/stanford-bunny.obj $A/fandisk.obj $A/rocker-arm.off $A/spot.obj $A/teapot.obj
  $A/woody.obj)

step horse "$M" build $A/horse.ply -o "$OUT/horse.exr" --up +z --json
step horse_unoptimized "$M" build $A/horse.ply -o "$OUT/horse-unoptimized.exr" --no-optimize --json
step horse_no_growth "$M" build $A/horse.ply -o "$OUT/horse-no-growth.exr" --no-grow-charts --json
for loss in 0.001 0.002; do
  step "horse_grow_loss_$loss" "$M" build $A/horse.ply -o "$OUT/horse-loss.exr" --no-optimize --grow-stretch-loss $loss \
    --levels 1 --json
done
step horse_seeds "$M" build $A/horse.ply -o "$OUT/horse-seeds.exr" --seeds 9 --no-grow-charts --json
step horse_threads_1 "$M" --threads 1 build $A/horse.ply -o "$OUT/horse-threads.exr" --levels 1 --metric-samples 0 --json
step horse_threads_2 "$M" --threads 2 build $A/horse.ply -o "$OUT/horse-threads.exr" --levels 1 --metric-samples 0 --json
step fandisk_unoptimized "$M" build $A/fandisk.obj -o "$OUT/fandisk-unoptimized.exr" --no-optimize --levels 1 --json
step fandisk "$M" build $A/fandisk.obj -o "$OUT/fandisk.exr" --levels 1 --json
for mesh in "${ASSETS[@]}"; do
  name=$(basename "${mesh%.*}")
  step "regularize_${name}_0" "$M" build "$mesh" -o "$OUT/regularize.exr" --levels 1 --json
  step "regularize_${name}_10" "$M" build "$mesh" -o "$OUT/regularize.exr" --levels 1 --regularize 10 --json
done
step compare_horse_mcgim "$M" compare $A/horse.ply "$OUT/horse.exr" --json
for budget in 262144 1048576 4194304; do
  step "horse_budget_$budget" "$M" build $A/horse.ply -o "$OUT/horse-$budget.exr" --budget $budget --levels 1 --json
done
for times in 1 2; do
  wanted "compare_horse_flat_$times" && prepare "the flat subdivision" env PYTHONPATH="$BUILD_DIR/python" \
    /usr/bin/python3 tools/subdivide_flat.py $A/horse.ply "$OUT/horse-flat-$times.obj" $times
  step "compare_horse_flat_$times" "$M" compare $A/horse.ply "$OUT/horse-flat-$times.obj" --json
done
if wanted compare_horse_draco11; then
  prepare "the Draco round trip" draco_encoder -i $A/horse.ply -o "$OUT/horse-qp11.drc" -cl 10 -qp 11 --skip NORMAL
  prepare "the Draco round trip" draco_decoder -i "$OUT/horse-qp11.drc" -o "$OUT/horse-qp11.ply"
fi
step compare_horse_draco11 "$M" compare $A/horse.ply "$OUT/horse-qp11.ply" --json
wanted info_horse_mcz compare_horse_mcz && prepare "horse.mcz" "$M" encode "$OUT/horse.exr" -o "$OUT/horse.mcz"
step info_horse_mcz "$M" info "$OUT/horse.mcz" --json
step compare_horse_mcz "$M" compare $A/horse.ply "$OUT/horse.mcz" --json
step engine "$M" bench engine --json
step scene_level0 "$M" bench scene "$OUT/horse.exr" --frames 9 --occlusion --json
step scene_auto "$M" bench scene "$OUT/horse.exr" --frames 9 --occlusion --lod auto --json
step table1 "$M" table1 "${ASSETS[@]}" --markdown "$OUT/table1.md" --csv "$OUT/table1.csv"
step builder "$M" bench builder --subdivisions 2 --csv "$OUT/bench-builder.csv" --json-file "$OUT/bench-builder-rows.json" \
  --json
step charts "$M" bench charts --budgets 16384 --json
step lod "$M" bench lod --csv "$OUT/bench-lod.csv" --json
step compress "$M" bench compress --out-dir "$OUT/bench-compress" --json
# A Google Benchmark target: its JSON on stdout (the step's file), what it prints on stderr (the step's log).
gbench_json() { "$1" --benchmark_out=/dev/fd/3 --benchmark_out_format=json 3>&1 1>&2; }
for b in "$BUILD_DIR"/bench/bench_*; do
  [ -x "$b" ] || continue
  step "gbench/$(basename "$b")" gbench_json "$b"
done
echo "collect_results.sh: figures in $OUT" >&2
