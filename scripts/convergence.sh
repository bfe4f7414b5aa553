#!/usr/bin/env bash
# Convergence of the path tracer on DamagedHelmet under sunrise.exr (issue 12):
# RMSE against a high-spp reference at 4, 16 and 64 spp (expect ~1/sqrt(spp): the
# 4 -> 64 ratio within 2.8..5.5), and environment importance sampling + MIS against
# BSDF sampling alone at 16 spp (expect at most half the RMSE).
#
# The sun of sunrise.exr (radiance up to 34,560) makes glints a few texels wide: a
# pixel's error is heavy-tailed (one pixel can hold most of an image's squared error),
# so one image's RMSE is a noisy estimate of the expected error. Each error is
# therefore the root of the mean squared error over SEEDS independent renders (seeds
# 10, 11, ...), against a reference of a different seed (1).
#
# Path regularisation (on by default, src/integrator/regularize.rs) is what makes the
# caustic part of that tail converge; EXTRA="--no-regularize" measures without it (every
# render, the reference too, gets EXTRA).
#
# usage: scripts/convergence.sh [SIZE] [REF_SPP] [SEEDS]   (defaults 192, 4096 and 4)
# Needs a release build (cargo build --release) and ../shared; about 5 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-192}
ref_spp=${2:-4096}
seeds=${3:-4}
bin=target/release/satrender
model=../shared/models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb
env=../shared/envmaps/sunrise.exr
for f in "$model" "$env" "$bin"; do
    [ -e "$f" ] || { echo "skipped: $f not present"; exit 0; }
done
out=$(mktemp -d)
read -r -a extra <<<"${EXTRA:-}"
common=("$model" --env "$env" --integrator path --width "$size" --height "$size" -q "${extra[@]}")
rmse() { "$bin" diff "$1" "$2" --json | sed -n 's/^  "rmse": \([^,]*\),/\1/p'; }
echo "reference: $ref_spp spp (seed 1) ..."
"$bin" render "${common[@]}" --spp "$ref_spp" --seed 1 -o "$out/ref.exr"
# Root of the mean over the seeds of each render's MSE (diff's RMSE squared).
mean_rmse() {
    local label=$1; shift
    local sq=()
    for k in $(seq 0 $((seeds - 1))); do
        "$bin" render "${common[@]}" "$@" --seed $((10 + k)) -o "$out/$label.$k.exr"
        sq+=("$(rmse "$out/ref.exr" "$out/$label.$k.exr")")
    done
    python3 -c 'import sys, math; v = [float(x) for x in sys.argv[1:]]; print(math.sqrt(sum(x * x for x in v) / len(v)))' "${sq[@]}"
}
declare -A e
for spp in 4 16 64; do
    e[$spp]=$(mean_rmse "s$spp" --spp "$spp")
    echo "path, env IS + MIS, $spp spp: RMSE ${e[$spp]} (over $seeds seeds)"
done
b16=$(mean_rmse bsdf16 --spp 16 --no-env-sampling)
echo "path, BSDF sampling only, 16 spp: RMSE $b16 (over $seeds seeds)"
python3 - "${e[4]}" "${e[64]}" "${e[16]}" "$b16" <<'PY'
import sys
e4, e64, e16, b16 = map(float, sys.argv[1:])
r = e4 / e64
print(f"4 -> 16 and 16 -> 64 spp error ratios {e4 / e16:.2f}, {e16 / e64:.2f} (1/sqrt(spp) predicts 2)")
print(f"4 -> 64 spp error ratio {r:.2f} (1/sqrt(spp) predicts 4; accepted 2.8..5.5): {'ok' if 2.8 <= r <= 5.5 else 'FAIL'}")
print(f"16 spp: IS+MIS / BSDF-only RMSE = {e16 / b16:.3f} (accepted <= 0.5): {'ok' if e16 <= 0.5 * b16 else 'FAIL'}")
PY
echo "images in $out"
