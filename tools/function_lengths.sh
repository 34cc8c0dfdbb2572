#!/usr/bin/env bash
# tools/function_lengths.sh [--max N] [--top K]: the functions of the tracked C++ sources (lambdas counted in
# the function around them), longest first, from their signature's line to their closing brace (universal-ctags).
# --max N: exit 1 when one is longer than N lines, listing those. --top K: list the K longest (default 20).
set -euo pipefail
cd "$(dirname "$0")/.."
max=0
top=20
while [ $# -gt 0 ]; do
  case "$1" in
    --max) max=$2; shift 2 ;;
    --top) top=$2; shift 2 ;;
    *) echo "usage: tools/function_lengths.sh [--max N] [--top K]" >&2; exit 2 ;;
  esac
done
command -v ctags >/dev/null || { echo "function_lengths.sh: ctags (universal-ctags) is missing" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cpp' '*.h')
lengths=$(ctags --fields=+ne --c++-kinds=f --language-force=C++ -o - "${files[@]}" | awk -F'\t' '
  $1 !~ /^__anon/ {
    line = ""; end = ""
    for (i = 4; i <= NF; i++) {
      if ($i ~ /^line:/) line = substr($i, 6)
      if ($i ~ /^end:/) end = substr($i, 5)
    }
    if (line != "" && end != "") printf "%5d %s:%s %s\n", end - line + 1, $2, line, $1
  }' | sort -rn)
if [ "$max" -gt 0 ]; then
  over=$(awk -v max="$max" '$1 > max' <<<"$lengths")
  if [ -n "$over" ]; then
    echo "function_lengths.sh: functions longer than $max lines:" >&2
    echo "$over" >&2
    exit 1
  fi
  echo "function_lengths.sh: no function longer than $max lines (the longest: $(head -1 <<<"$lengths" | sed 's/^ *//'))"
else
  head -n "$top" <<<"$lengths"
fi
