#!/usr/bin/env bash
# Renders DamagedHelmet with the BVH backend from a build with the `embree` feature and
# one without, and checks that every channel of the two EXRs is bit-identical (issue 16:
# no flush-to-zero / denormals-are-zero, so the feature cannot change the BVH's image).
# Usage: scripts/ftz-identity.sh [MODELS_DIR]   (default ../shared/models)
set -euo pipefail
cd "$(dirname "$0")/.."
models="${1:-../shared/models}"
scene="$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"
[ -f "$scene" ] || { echo "skipped: $scene not found"; exit 0; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo build --release --quiet
cp target/release/satrender "$out/with-embree"
cargo build --release --quiet --no-default-features
cp target/release/satrender "$out/without-embree"
for b in with-embree without-embree; do
  "$out/$b" render "$scene" -o "$out/$b.exr" --backend bvh --width 320 --height 320 \
    --aov all --compression none -q
done
# Uncompressed scan lines in increasing order: the files may differ only in the 4 bytes
# of the satrender.renderTime attribute, so every channel of every pixel must match.
differing=$(cmp -l "$out/with-embree.exr" "$out/without-embree.exr" | wc -l || true)
if [ "$differing" -gt 4 ]; then
  echo "FAIL: $differing bytes differ between the two builds' images"
  exit 1
fi
echo "OK: the BVH image is bit-identical with and without the embree feature ($differing header bytes differ: the render time)"
