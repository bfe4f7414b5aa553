#!/usr/bin/env bash
# Convergence of the path tracer on DamagedHelmet under sunrise.exr (issue 12):
# RMSE against a high-spp reference at 4, 16 and 64 spp (expect ~1/sqrt(spp): the
# 4 -> 64 ratio within 2.8..5.5), and environment importance sampling + MIS against
# BSDF sampling alone at 16 spp (expect at most half the RMSE).
#
# usage: scripts/convergence.sh [SIZE] [REF_SPP]   (defaults 96 and 1024)
# Needs a release build (cargo build --release) and ../shared.
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-96}
ref_spp=${2:-1024}
bin=target/release/satrender
model=../shared/models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb
env=../shared/envmaps/sunrise.exr
for f in "$model" "$env" "$bin"; do
    [ -e "$f" ] || { echo "skipped: $f not present"; exit 0; }
done
out=$(mktemp -d)
common=("$model" --env "$env" --integrator path --width "$size" --height "$size" -q)
rmse() { "$bin" diff "$1" "$2" --json | sed -n 's/^  "rmse": \([^,]*\),/\1/p'; }
echo "reference: $ref_spp spp (seed 1) ..."
"$bin" render "${common[@]}" --spp "$ref_spp" --seed 1 -o "$out/ref.exr"
declare -A e
for spp in 4 16 64; do
    "$bin" render "${common[@]}" --spp "$spp" -o "$out/s$spp.exr"
    e[$spp]=$(rmse "$out/ref.exr" "$out/s$spp.exr")
    echo "path, env IS + MIS, $spp spp: RMSE ${e[$spp]}"
done
"$bin" render "${common[@]}" --spp 16 --no-env-sampling -o "$out/bsdf16.exr"
b16=$(rmse "$out/ref.exr" "$out/bsdf16.exr")
echo "path, BSDF sampling only, 16 spp: RMSE $b16"
python3 - "${e[4]}" "${e[64]}" "${e[16]}" "$b16" <<'PY'
import sys
e4, e64, e16, b16 = map(float, sys.argv[1:])
r = e4 / e64
print(f"4 -> 64 spp error ratio {r:.2f} (1/sqrt(spp) predicts 4; accepted 2.8..5.5): {'ok' if 2.8 <= r <= 5.5 else 'FAIL'}")
print(f"16 spp: IS+MIS / BSDF-only RMSE = {e16 / b16:.3f} (accepted <= 0.5): {'ok' if e16 <= 0.5 * b16 else 'FAIL'}")
PY
echo "images in $out"
