#!/usr/bin/env bash
# Scale test (issue 14, item 6): the generated terrain with TRIANGLES triangles
# (`satrender render --terrain N`: 25 flat meshes, fractal heightfield, flyover
# camera) rendered at 1920x1080 by each backend. Per backend and run it reports the
# accelerator build time (the renderer's own "<backend> built in X s" line, wall clock),
# the render time, the whole process's wall time and peak RSS (GNU time's "Maximum
# resident set size"), then the medians and the BVH/Embree build-time ratio
# (target: <= 2). Runs alternate between the backends so both see the same load.
# Usage: scripts/scale.sh [path/to/satrender] [TRIANGLES] [RUNS] [extra render flags...]
#   default: target/release/satrender, 10000000, 3 runs.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/satrender}
tris=${2:-10000000}
runs=${3:-3}
shift $(( $# < 3 ? $# : 3 ))
[ -x /usr/bin/time ] || { echo "scale: needs GNU time (/usr/bin/time)" >&2; exit 1; }
[ -x "$bin" ] || { echo "scale: $bin not found (cargo build --release)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
backends="embree bvh"
"$bin" render --help | grep -q -- '--backend' || backends=bvh

echo "scale: $tris triangles at 1920x1080, $runs run(s) per backend; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-7s %4s %10s %10s %10s %12s\n' backend run build_s render_s wall_s peak_rss_MB
for run in $(seq 1 "$runs"); do
  for b in $backends; do
    log="$tmp/$b.$run.log"
    /usr/bin/time -v "$bin" render --terrain "$tris" --width 1920 --height 1080 \
      --backend "$b" -v -o "$tmp/$b.exr" "$@" >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
    build=$(sed -n "s/^$b built in \([0-9.]*\) s$/\1/p" "$log")
    render=$(sed -n 's/^rendered .* in \([0-9.]*\) s:.*/\1/p' "$log")
    rss=$(sed -n 's/.*Maximum resident set size (kbytes): \([0-9]*\)/\1/p' "$log")
    wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): \(.*\)/\1/p' "$log" |
      awk -F: '{ s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; print s }')
    printf '%-7s %4d %10s %10s %10s %12d\n' "$b" "$run" "$build" "$render" "$wall" $((rss / 1024))
    echo "$b $build $render $wall $rss" >>"$tmp/rows"
  done
done
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "medians:"
for b in $backends; do
  col() { awk -v b="$b" -v c="$1" '$1 == b { print $c }' "$tmp/rows" | median; }
  printf '  %-7s build %s s, render %s s, wall %s s, peak RSS %s MB\n' \
    "$b" "$(col 2)" "$(col 3)" "$(col 4)" "$(col 5 | awk '{ printf "%.0f", $1 / 1024 }')"
done
if [ "$backends" = "embree bvh" ]; then
  # Ratio of the medians, and the median of the per-run ratios (same-run pairs).
  ratios=$(awk '$1 == "embree" { e[++i] = $2 } $1 == "bvh" { b[++j] = $2 } END { for (k = 1; k <= i; k++) print b[k] / e[k] }' "$tmp/rows")
  echo "  bvh/embree build time: per run $(echo $ratios | tr '\n' ' '), median $(echo "$ratios" | median) (target <= 2)"
fi
