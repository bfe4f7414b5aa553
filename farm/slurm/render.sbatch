#!/usr/bin/env bash
#SBATCH --job-name=satrender
#SBATCH --output=satrender-%A_%a.log
#
# satrender as a Slurm array job: one array task per (frame, tile), then one assembly job
# that runs only if every task succeeded (--dependency=afterok) and writes
# $OUTPUT_DIR/frame.NNNN.exr per frame, bit-identical to a full render.
#
#   Submit both jobs:   SCENE=/abs/scene.glb OUTPUT_DIR=/abs/out farm/slurm/render.sbatch submit
#   (what it runs:      sbatch --array=0-(FRAMES*TILES_X*TILES_Y-1) render.sbatch task
#                       sbatch --dependency=afterok:<array job> render.sbatch assemble)
#   One task by hand:   SLURM_ARRAY_TASK_ID=3 SCENE=... OUTPUT_DIR=... bash farm/slurm/render.sbatch task
#   Assemble by hand:   SCENE=... OUTPUT_DIR=... bash farm/slurm/render.sbatch assemble
#
# Settings come from the environment (sbatch passes it on with --export=ALL):
#   SATRENDER (default satrender), SCENE, OUTPUT_DIR, WIDTH (1920), HEIGHT (1080),
#   TILES_X (2), TILES_Y (2), FRAME_START (1), FRAME_END (1), FPS (24), SPP (1), AOV (""),
#   RENDER_ARGS ("": more `satrender render` options, split at spaces),
#   SBATCH_ARGS ("": extra sbatch options for both jobs, e.g. "--partition=render").
# Task id T maps to frame FRAME_START + T / (TILES_X*TILES_Y) and tile T % (TILES_X*TILES_Y).
# Frame F shows the file's animation at F / FPS seconds (`satrender render --frame F --fps FPS`).
set -euo pipefail

SATRENDER=${SATRENDER:-satrender}
WIDTH=${WIDTH:-1920}
HEIGHT=${HEIGHT:-1080}
TILES_X=${TILES_X:-2}
TILES_Y=${TILES_Y:-2}
FRAME_START=${FRAME_START:-1}
FRAME_END=${FRAME_END:-1}
FPS=${FPS:-24}
SPP=${SPP:-1}
AOV=${AOV:-}
RENDER_ARGS=${RENDER_ARGS:-}
SBATCH_ARGS=${SBATCH_ARGS:-}
: "${SCENE:?set SCENE to the glTF scene}"
: "${OUTPUT_DIR:?set OUTPUT_DIR to the output directory}"

tiles=$((TILES_X * TILES_Y))
frames=$((FRAME_END - FRAME_START + 1))
if ((tiles < 1 || frames < 1)); then
  echo "render.sbatch: need TILES_X, TILES_Y >= 1 and FRAME_END >= FRAME_START" >&2
  exit 2
fi
tile_file() { printf '%s/tiles/frame.%04d.tile.%d.exr' "$OUTPUT_DIR" "$1" "$2"; }

case "${1:-task}" in
  submit)
    # Run outside Slurm: submits the array job, then the assembly job depending on it.
    # shellcheck disable=SC2086
    job=$(sbatch --parsable --export=ALL $SBATCH_ARGS --array="0-$((frames * tiles - 1))" "$0" task)
    job=${job%%;*} # --parsable prints "jobid[;cluster]"
    # shellcheck disable=SC2086
    sbatch --parsable --export=ALL $SBATCH_ARGS --job-name=satrender-assemble \
      --dependency="afterok:$job" "$0" assemble
    ;;
  task)
    id=${SLURM_ARRAY_TASK_ID:?not an array task: set SLURM_ARRAY_TASK_ID (0 to $((frames * tiles - 1)))}
    if ((id < 0 || id >= frames * tiles)); then
      echo "render.sbatch: SLURM_ARRAY_TASK_ID=$id is outside 0..$((frames * tiles - 1))" >&2
      exit 2
    fi
    frame=$((FRAME_START + id / tiles))
    tile=$((id % tiles))
    threads=()
    [ -n "${SLURM_CPUS_PER_TASK:-}" ] && threads=(--threads "$SLURM_CPUS_PER_TASK")
    mkdir -p "$OUTPUT_DIR/tiles"
    # RENDER_ARGS is split at spaces on purpose (pass-through options).
    # shellcheck disable=SC2086
    exec "$SATRENDER" render "$SCENE" -o "$(tile_file "$frame" "$tile")" \
      --width "$WIDTH" --height "$HEIGHT" --tile "$tile" --tiles "$TILES_X,$TILES_Y" \
      --frame "$frame" --fps "$FPS" --spp "$SPP" --aov "$AOV" "${threads[@]}" $RENDER_ARGS
    ;;
  assemble)
    for ((frame = FRAME_START; frame <= FRAME_END; frame++)); do
      files=()
      for ((i = 0; i < tiles; i++)); do files+=("$(tile_file "$frame" "$i")"); done
      # Every expected tile is named: a missing one is an error naming the file.
      "$SATRENDER" assemble -o "$(printf '%s/frame.%04d.exr' "$OUTPUT_DIR" "$frame")" "${files[@]}"
      rm -f "${files[@]}"
    done
    ;;
  *)
    echo "usage: render.sbatch [submit|task|assemble]" >&2
    exit 2
    ;;
esac
