#!/bin/bash
# The size / deviation trade-off of the .qlod tolerance (format-spec/qlod.md §14):
# bakes MESH at each tolerance and measures its levels of 11000, 5000 and 3000 quads with
# `quadlod stats --reference` (homeometry standard deviation, mean distance in 1e-3 of the
# reference's bounding-box diagonal).
#
#   tools/tolerance_sweep.sh [MESH] [TOLERANCE...]
#   (defaults: ../shared/data/meshes/bunny.obj, 0.1 0.15 0.2 0.3 0.5)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
q=$root/target/release/quadlod
mesh=${1:-$root/../shared/data/meshes/bunny.obj}
shift || true
tols=${*:-0.1 0.15 0.2 0.3 0.5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| tolerance | bytes | h std 11K / 5K / 3K | mean distance e-3 11K / 5K / 3K |"
echo "|---|---|---|---|"
for t in $tols; do
  "$q" -q bake "$mesh" -o "$tmp/l.qlod" --tolerance "$t" >/dev/null 2>&1
  bytes=$(stat -c %s "$tmp/l.qlod")
  std=(); dist=()
  for n in 11000 5000 3000; do
    "$q" -q extract "$tmp/l.qlod" --quads "$n" -o "$tmp/l$n.obj" >/dev/null 2>&1
    read -r s d < <("$q" stats "$tmp/l$n.obj" --reference "$mesh" --json | python3 -c \
      'import json,sys; j=json.load(sys.stdin); print("%.3f %.3f" % (j["homeometry"]["all"]["std"], 1e3*j["reference_comparison"]["hausdorff"]["mean"]))')
    std+=("$s"); dist+=("$d")
  done
  echo "| $t | $bytes | ${std[0]} / ${std[1]} / ${std[2]} | ${dist[0]} / ${dist[1]} / ${dist[2]} |"
done
