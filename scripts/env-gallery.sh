#!/usr/bin/env bash
# Gallery of models under HDR environments (issue 12): DamagedHelmet, FlightHelmet and
# MetalRoughSpheresNoTextures under the courtyard, sunset and studio maps of
# ../shared/envmaps, path integrator, assembled into one PNG with the tone-mapped
# previews satrender writes (rows: models, columns: environments).
#
# usage: scripts/env-gallery.sh [OUT.png] [SIZE] [SPP]
#   defaults: docs/gallery/environments.png, 256, 64
#   env: SATRENDER (binary, default target/release/satrender), SATRENDER_MODELS,
#        SATRENDER_ENVMAPS (default ../shared/models, ../shared/envmaps).
# Needs python3 with Pillow to assemble the sheet.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/docs/gallery/environments.png}
size=${2:-256}
spp=${3:-64}
bin=${SATRENDER:-$root/target/release/satrender}
models=${SATRENDER_MODELS:-$root/../shared/models}
envmaps=${SATRENDER_ENVMAPS:-$root/../shared/envmaps}
scenes=("$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"
    "$models/FlightHelmet/glTF/FlightHelmet.gltf"
    "$models/features/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb")
envs=(courtyard sunset studio)
for f in "$bin" "${scenes[@]}"; do
    [[ -e "$f" ]] || { echo "env-gallery: $f not found, skipped"; exit 0; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cells=()
for scene in "${scenes[@]}"; do
    name=$(basename "$scene")
    name=${name%.*}
    for env in "${envs[@]}"; do
        png="$tmp/$name-$env.png"
        log=$("$bin" render "$scene" --env "$envmaps/$env.exr" --integrator path --spp "$spp" \
            --width "$size" --height "$size" -o "$tmp/$name-$env.exr" --preview "$png" 2>&1)
        echo "$name / $env: $(sed -n 's/^rendered \([^:]*\):.*/\1/p' <<<"$log" | tail -n 1)"
        cells+=("$png|$name|$env")
    done
done
python3 - "$out" "${#envs[@]}" "${cells[@]}" <<'PY'
import sys
from PIL import Image, ImageDraw
out, cols, cells = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
ims = [Image.open(c.split("|")[0]).convert("RGB") for c in cells]
w, h = ims[0].size
rows = (len(ims) + cols - 1) // cols
sheet = Image.new("RGB", (cols * w, rows * h), (0, 0, 0))
draw = ImageDraw.Draw(sheet)
for i, (im, c) in enumerate(zip(ims, cells)):
    _, model, env = c.split("|")
    x, y = (i % cols) * w, (i // cols) * h
    sheet.paste(im, (x, y))
    draw.text((x + 4, y + 4), f"{model} / {env}", fill=(255, 255, 255))
sheet.save(out)
print(f"wrote {out} ({cols * w}x{rows * h})")
PY
