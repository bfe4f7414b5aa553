#!/usr/bin/env bash
# satrender against Blender's Cycles at equal error (see scripts/cycles_compare.py).
# Sets up a Python 3.11 virtual environment with `bpy` (Blender as a module, from
# PyPI, ~370 MB) on first use.
#
# usage: scripts/cycles-compare.sh [OUTDIR]
#   env: SATRENDER   the binary (default: target/release/satrender, built if missing)
#        SCENE       glTF scene (default: DamagedHelmet from SATRENDER_MODELS)
#        SIZE        image side in pixels (default 800)
#        THREADS     threads for both renderers (default 2)
#        REF_SPP     samples of each renderer's reference (default 1024)
#        CYCLES_SPP  Cycles sample counts (default 1,2,4,8,16,32)
#        VENV        the virtual environment (default: target/bpy-venv)
#        REUSE_REFS=1  keep references rendered earlier with the same size and samples
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/target/cycles-compare}
bin=${SATRENDER:-$root/target/release/satrender}
models=${SATRENDER_MODELS:-$root/../shared/models}
scene=${SCENE:-$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb}
venv=${VENV:-$root/target/bpy-venv}

[[ -f "$scene" ]] || { echo "cycles-compare: $scene not found (set SCENE or SATRENDER_MODELS)" >&2; exit 1; }
command -v python3.11 >/dev/null || { echo "cycles-compare: bpy needs Python 3.11 (python3.11 not found)" >&2; exit 1; }
if [[ ! -x "$bin" ]]; then
    (cd "$root" && cargo build --release --quiet)
fi
if [[ ! -x "$venv/bin/python" ]] || ! "$venv/bin/python" -c "import bpy" 2>/dev/null; then
    python3.11 -m venv "$venv"
    "$venv/bin/pip" install --quiet bpy
fi
exec "$venv/bin/python" "$root/scripts/cycles_compare.py" --satrender "$bin" --scene "$scene" \
    --out "$out" --size "${SIZE:-800}" --threads "${THREADS:-2}" --ref-spp "${REF_SPP:-1024}" \
    --cycles-spp "${CYCLES_SPP:-1,2,4,8,16,32}"
