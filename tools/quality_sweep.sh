#!/bin/bash
# Quality of `quadlod simplify` averaged over several targets around each ratio, so that one
# level does not decide: the simplifier is chaotic (one refused operation reshuffles all that
# follows), and a change that helps on average can still lose a single level, or the other way
# round. For each mesh and ratio r, simplifies to r * (1 + k / 20) of the input's quads for
# k = -2..2 and prints each level's Table 1 columns (`quadlod stats --reference`) and their
# mean: regular %, homeometry min / max / std, mean and max distance (1e-3 of the bbox
# diagonal) and flipped faces.
#
#   tools/quality_sweep.sh [BIN] [RATIO...] -- [MESH...]
#   (defaults: target/release/quadlod, ratios 0.3333 0.1429, every mesh in ../shared/data/meshes)
#
# Run it with two binaries (e.g. a worktree of the previous commit) and compare the MEAN lines.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/target/release/quadlod}
shift || true
ratios=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do ratios+=("$1"); shift; done
[ $# -gt 0 ] && shift
[ ${#ratios[@]} -eq 0 ] && ratios=(0.3333 0.1429)
meshes=("$@")
if [ ${#meshes[@]} -eq 0 ]; then
  for m in "$root"/../shared/data/meshes/*.{obj,off,ply}; do [ -e "$m" ] && meshes+=("$m"); done
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "mesh ratio quads reg hmin hmax hstd dist_mean dist_max flipped"
for mesh in "${meshes[@]}"; do
  name=$(basename "$mesh")
  for r in "${ratios[@]}"; do
    rows=()
    for k in -2 -1 0 1 2; do
      f=$(python3 -c "print('%.4f' % ($r * (1 + $k / 20)))")
      "$bin" -q simplify "$mesh" --ratio "$f" -o "$tmp/out.obj" >/dev/null 2>&1
      row=$("$bin" stats "$tmp/out.obj" --reference "$mesh" --json 2>/dev/null | python3 -c '
import json, sys
j = json.load(sys.stdin)
h = j["homeometry"]["all"]
rc = j["reference_comparison"]
print("%d %.1f %.3f %.3f %.3f %.3f %.2f %d" % (j["counts"]["faces"], j["valence"]["regular_interior_pct"] or 0,
      h["min"], h["max"], h["std"], 1e3 * rc["hausdorff"]["mean"], 1e3 * rc["hausdorff"]["max"],
      rc["flipped"]["flipped_faces"]))')
      echo "$name $f $row"
      rows+=("$row")
    done
    printf '%s\n' "${rows[@]}" | awk -v n="$name" -v r="$r" '
      { for (i = 2; i <= 8; i++) s[i] += $i }
      END { printf "%s %s MEAN", n, r; for (i = 2; i <= 8; i++) printf " %.3f", s[i] / NR; print "" }'
  done
done
