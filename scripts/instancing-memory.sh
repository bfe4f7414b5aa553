#!/usr/bin/env bash
# Peak memory of instancing (issue 13): a generated glTF places one mesh N times with
# EXT_mesh_gpu_instancing; its render's peak RSS is compared with the render of the same
# mesh placed once plus the N instance transforms (40 bytes of TRS each in the file):
#   ratio = RSS(N instances) / (RSS(1 instance) + N * 40 B)        (target: <= 1.2)
# for each backend, and, for contrast, the expansion (`--no-instancing`) at a smaller N.
# Peak RSS is GNU time's "Maximum resident set size" of the whole process. Rows with
# `--aa off` isolate the scene and accelerator (what instancing changes); rows with the
# default adaptive antialiasing also count its refinement buffers, which grow with the
# number of edge pixels (a field of N small objects has far more than one big one).
# Usage: scripts/instancing-memory.sh [path/to/satrender] [N] [RINGS]
#   default: target/release/satrender, N = 10000, RINGS = 256 (mesh of 2*RINGS*2*RINGS
#   triangles, minus the poles: 261,120 for 256).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/satrender}
n=${2:-10000}
rings=${3:-256}
[ -x /usr/bin/time ] || { echo "instancing-memory: needs GNU time (/usr/bin/time)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Writes a .glb: a bumpy sphere with RINGS latitude rings, placed COUNT times on a grid
# (EXT_mesh_gpu_instancing TRANSLATION/ROTATION/SCALE; every third instance mirrored).
gen() {
  python3 - "$1" "$2" "$rings" <<'EOF'
import json, math, struct, sys
out, count, rings = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
nlat, nlon = rings, 2 * rings
pos, nrm = [], []
for i in range(nlat + 1):
    th = math.pi * i / nlat
    for j in range(nlon):
        ph = 2 * math.pi * j / nlon
        d = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
        r = 1 + 0.1 * math.sin(3 * ph) * math.sin(2 * th)
        pos += [c * r for c in d]; nrm += d
idx = []
for i in range(nlat):
    for j in range(nlon):
        a, b = i * nlon + j, i * nlon + (j + 1) % nlon
        c, d = (i + 1) * nlon + (j + 1) % nlon, (i + 1) * nlon + j
        if i > 0: idx += [a, b, d]
        if i + 1 < nlat: idx += [b, c, d]
side = max(1, math.ceil(math.sqrt(count)))
t, r, s = [], [], []
for k in range(count):
    t += [3.0 * (k % side), 0.0, 3.0 * (k // side)]
    a = 0.618 * k
    r += [0.0, math.sin(a / 2), 0.0, math.cos(a / 2)]
    sc = 0.7 + 0.3 * ((k * 37) % 11) / 10
    s += [-sc if k % 3 == 0 else sc, sc, sc]
chunks = [struct.pack(f"<{len(pos)}f", *pos), struct.pack(f"<{len(nrm)}f", *nrm),
          struct.pack(f"<{len(idx)}I", *idx), struct.pack(f"<{len(t)}f", *t),
          struct.pack(f"<{len(r)}f", *r), struct.pack(f"<{len(s)}f", *s)]
views, off = [], 0
for c in chunks:
    views.append({"buffer": 0, "byteOffset": off, "byteLength": len(c)}); off += len(c)
nv = len(pos) // 3
acc = [
    {"bufferView": 0, "componentType": 5126, "count": nv, "type": "VEC3",
     "min": [min(pos[i::3]) for i in range(3)], "max": [max(pos[i::3]) for i in range(3)]},
    {"bufferView": 1, "componentType": 5126, "count": nv, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5125, "count": len(idx), "type": "SCALAR"},
    {"bufferView": 3, "componentType": 5126, "count": count, "type": "VEC3"},
    {"bufferView": 4, "componentType": 5126, "count": count, "type": "VEC4"},
    {"bufferView": 5, "componentType": 5126, "count": count, "type": "VEC3"},
]
doc = {"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_mesh_gpu_instancing"],
       "scene": 0, "scenes": [{"nodes": [0]}],
       "nodes": [{"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": {
           "attributes": {"TRANSLATION": 3, "ROTATION": 4, "SCALE": 5}}}}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
       "buffers": [{"byteLength": off}], "bufferViews": views, "accessors": acc}
js = json.dumps(doc).encode(); js += b" " * (-len(js) % 4)
binary = b"".join(chunks); binary += b"\0" * (-len(binary) % 4)
with open(out, "wb") as f:
    f.write(struct.pack("<III", 0x46546C67, 2, 28 + len(js) + len(binary)))
    f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
    f.write(struct.pack("<II", len(binary), 0x004E4942) + binary)
EOF
}

# Peak RSS in KiB of rendering $1 with the remaining flags.
rss() {
  local scene=$1; shift
  /usr/bin/time -f "%M" -o "$tmp/rss" "$bin" render "$scene" -o "$tmp/out.exr" --width 160 -q \
    --max-triangles 1000000000000 "$@" >/dev/null
  cat "$tmp/rss"
}

gen "$tmp/one.glb" 1
gen "$tmp/many.glb" "$n"
# The expansion holds every copy: keep it near 2 M triangles (the mesh has ~4 RINGS^2).
small=$(( 2000000 / (4 * rings * rings) ))
small=$(( small < 2 ? 2 : (small > n / 10 ? n / 10 : small) ))
gen "$tmp/small.glb" "$small"
"$bin" info "$tmp/one.glb" | grep -E "^triangles"
echo "mesh: $rings rings; N = $n instances; renders 160 px wide"
echo "| backend | aa | RSS 1 instance (KiB) | RSS $n instances (KiB) | ratio to 1 + transforms | RSS $small instanced | RSS $small expanded |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for b in embree bvh; do
  "$bin" render --help | grep -q "embree" || [ "$b" = bvh ] || continue
  for aa in off adaptive; do
    one=$(rss "$tmp/one.glb" --backend "$b" --aa "$aa")
    many=$(rss "$tmp/many.glb" --backend "$b" --aa "$aa")
    si=$(rss "$tmp/small.glb" --backend "$b" --aa "$aa")
    se=$(rss "$tmp/small.glb" --backend "$b" --aa "$aa" --no-instancing)
    ratio=$(python3 -c "print(f'{$many / ($one + $n * 40 / 1024):.3f}')")
    echo "| $b | $aa | $one | $many | $ratio | $si | $se |"
  done
done
