#!/usr/bin/env bash
# Renders DamagedHelmet with the BVH backend from a build with the `embree` feature and
# one without, and checks that every channel of the two (uncompressed) EXRs is bit-identical (issue 16:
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
# The headers hold the same attributes, but in hash-map order and with different render
# times: compare everything after the header (offset table and every channel's pixels).
python3 - "$out/with-embree.exr" "$out/without-embree.exr" <<'PY'
import sys
def body(path):
    d = open(path, 'rb').read()
    i = 8  # magic + version
    while d[i] != 0:  # attribute: name\0 type\0 size value
        i = d.index(b'\0', i) + 1
        i = d.index(b'\0', i) + 1
        size = int.from_bytes(d[i:i + 4], 'little')
        i += 4 + size
    return d[i + 1:]
a, b = (body(p) for p in sys.argv[1:3])
if a != b:
    sys.exit("FAIL: the pixel data of the two builds' images differ")
print(f"OK: the BVH image is bit-identical with and without the embree feature ({len(a)} bytes after the header)")
PY
