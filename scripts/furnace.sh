#!/usr/bin/env bash
# White furnace through the command line (issue 12): a rough white dielectric sphere
# (glTF: base colour 1, metallic 0, roughness 0.5) inside a uniform radiance-1
# environment (a constant .hdr), path integrator, 64 spp. Prints the sphere's mean and
# maximum (fully covered pixels) and checks that the background is exactly 1; then the
# Lambertian-only variant (--lambertian-dielectrics), then the glTF sphere under a white
# sheen and a full clear coat (layered: at most the glTF sphere's mean).
# usage: scripts/furnace.sh [SIZE]   (default 128). Needs a release build, python3 + numpy
# + mitsuba (only to read EXR: pip install mitsuba numpy).
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-128}
bin=target/release/satrender
out=$(mktemp -d)
python3 scripts/lighting_scenes.py furnace-sphere "$out/sphere.gltf"
python3 scripts/lighting_scenes.py furnace-sphere-layered "$out/layered.gltf"
python3 scripts/lighting_scenes.py constant-env "$out/one.hdr"
for mode in gltf lambertian layered; do
    extra=()
    scene="$out/sphere.gltf"
    [ "$mode" = lambertian ] && extra=(--lambertian-dielectrics)
    [ "$mode" = layered ] && scene="$out/layered.gltf"
    "$bin" render "$scene" --env "$out/one.hdr" --integrator path --spp 64 \
        --width "$size" --height "$size" --aov Z -q "${extra[@]}" -o "$out/$mode.exr"
    python3 - "$out/$mode.exr" "$mode" <<'PY'
import sys
import mitsuba as mi
import numpy as np
mi.set_variant("scalar_rgb")
b = mi.Bitmap(sys.argv[1])
# Mitsuba >= 3.6 reads one multichannel bitmap (split() gives only '<root>'): name the
# channels from its struct.
s = b.struct_()
data = np.array(b)
ch = {s[i].name: data[:, :, i] for i in range(b.channel_count())}
rgb = np.stack([ch[c] for c in ("R", "G", "B")], -1)
a = ch["A"]
z = ch["Z"]
bg = z > 1e30
sphere = (~bg) & (a >= 1.0)
v = rgb.mean(-1)[sphere]
print(f"{sys.argv[2]:10s}: sphere mean {v.mean():.4f}, max {v.max():.4f} over {v.size} px; "
      f"background min {rgb[bg].min():.6f} max {rgb[bg].max():.6f}")
PY
done
