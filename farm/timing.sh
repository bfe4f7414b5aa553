#!/usr/bin/env bash
# Tile overhead of farm rendering: one full render vs the same frame as NX x NY tile
# tasks (each a separate process that loads the scene and builds its BVH and texture
# tables again), run one after another with all threads and N at a time with
# THREADS/N threads each, then assembled. Prints a Markdown table of medians.
#
#   farm/timing.sh [SCENE] [WIDTH] [HEIGHT] [NX] [NY] [RUNS]
# Defaults: DamagedHelmet (SATRENDER_MODELS or ../shared/models), 1920x1080, 2x2, 3 runs.
# SATRENDER (default target/release/satrender), THREADS (default nproc), RENDER_ARGS.
set -euo pipefail
cd "$(dirname "$0")/.."
models=${SATRENDER_MODELS:-../shared/models}
scene=${1:-$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb}
width=${2:-1920}
height=${3:-1080}
nx=${4:-2}
ny=${5:-2}
runs=${6:-3}
bin=${SATRENDER:-target/release/satrender}
threads=${THREADS:-$(nproc)}
read -r -a extra <<<"${RENDER_ARGS:-}"
if [ ! -f "$scene" ]; then
  echo "farm/timing.sh: skipped: scene $scene not found (set SATRENDER_MODELS)" >&2
  exit 0
fi
[ -x "$bin" ] || { echo "farm/timing.sh: build first: cargo build --release" >&2; exit 2; }
tiles=$((nx * ny))
parallel=$((threads < tiles ? threads : tiles))
per_task_threads=$((threads / parallel))
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }
since() { awk -v a="$(now)" -v b="$1" 'BEGIN { printf "%.3f", a - b }'; }
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
# Setup seconds (load + accelerator build + texture preparation) and render seconds of a
# `render -v` log.
setup_of() { grep -oE '(loaded .* in|built in|prepared for [A-Za-z]+ in) [0-9.]+ s' "$1" | grep -oE '[0-9.]+ s$' | awk '{s+=$1} END{printf "%.3f", s}'; }
render_of() { grep -oE '\) in [0-9.]+ s' "$1" | grep -oE '[0-9.]+' | awk '{printf "%.3f", $1}'; }

render() { # out log threads [tile]
  local out=$1 log=$2 t=$3
  shift 3
  "$bin" render "$scene" -o "$out" --width "$width" --height "$height" --threads "$t" -v "$@" "${extra[@]}" 2>"$log"
}

declare -a full_wall full_setup full_render seq_wall par_wall tile_setup tile_render asm_wall
for ((r = 0; r < runs; r++)); do
  t0=$(now)
  render "$work/full.exr" "$work/full.log" "$threads"
  full_wall+=("$(since "$t0")")
  full_setup+=("$(setup_of "$work/full.log")")
  full_render+=("$(render_of "$work/full.log")")

  t0=$(now)
  for ((i = 0; i < tiles; i++)); do
    render "$work/t$i.exr" "$work/t$i.log" "$threads" --tile "$i" --tiles "$nx,$ny"
  done
  seq_wall+=("$(since "$t0")")
  for ((i = 0; i < tiles; i++)); do
    tile_setup+=("$(setup_of "$work/t$i.log")")
    tile_render+=("$(render_of "$work/t$i.log")")
  done

  t0=$(now)
  for ((i = 0; i < tiles; i++)); do echo "$i"; done |
    xargs -P "$parallel" -I{} "$bin" render "$scene" -o "$work/p{}.exr" --width "$width" --height "$height" \
      --threads "$per_task_threads" --tile {} --tiles "$nx,$ny" -q "${extra[@]}"
  par_wall+=("$(since "$t0")")

  t0=$(now)
  "$bin" assemble -q -o "$work/frame.exr" "$work"/p*.exr
  asm_wall+=("$(since "$t0")")
done
"$bin" diff "$work/full.exr" "$work/frame.exr" | grep -E 'max \|err\||RMSE' | tr -s ' ' | paste -sd ';' |
  sed 's/^/assembled vs full: /'

m() { printf '%s\n' "$@" | median; }
echo
echo "$(basename "$scene") ${width}x${height}, $nx x $ny tiles, $threads threads, median of $runs runs"
echo
echo "| run | wall s | setup s (load+BVH+textures) | render s |"
echo "| --- | ---: | ---: | ---: |"
echo "| full render, 1 process x $threads threads | $(m "${full_wall[@]}") | $(m "${full_setup[@]}") | $(m "${full_render[@]}") |"
echo "| $tiles tile tasks in sequence, $threads threads each | $(m "${seq_wall[@]}") | $(m "${tile_setup[@]}") per task | $(m "${tile_render[@]}") per task |"
echo "| $tiles tile tasks, $parallel at a time x $per_task_threads threads | $(m "${par_wall[@]}") | | |"
echo "| assemble $tiles tiles | $(m "${asm_wall[@]}") | | |"
