#!/usr/bin/env bash
# Quality table: the default render (SAT filter, adaptive edge refinement), texture
# filters at one bundle per pixel without refinement (`--aa off`), and nearest at
# 4/16/64 jittered samples per pixel, against a `--filter nearest --spp 1024` reference
# (many jittered point samples with point-sampled textures converge to the true pixel
# average), per scene. Prints a Markdown table: error metrics from `satrender diff`
# (linear RMSE, PSNR, relMSE; tone-mapped RMSE and FLIP over the whole frame and split
# into edge and interior pixels, the edges found in the reference's Z and N AOVs, see
# src/metrics/regions.rs) and the render time that `satrender render` reports.
#
# usage: scripts/quality-table.sh [OUTDIR]
#   env: SATRENDER   the binary (default: target/release/satrender, built if missing)
#        SATRENDER_MODELS  sample models (default: ../shared/models)
#        WIDTH       image width (default 160)
#        HEIGHT      image height (default: follows the camera)
#        SCENES      space-separated .glb files (default: scenes/*.glb and DamagedHelmet)
#        REF_SPP     reference samples per pixel (default 1024)
#        THREADS     render threads (default: all cores)
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/target/quality}
bin=${SATRENDER:-$root/target/release/satrender}
models=${SATRENDER_MODELS:-$root/../shared/models}
width=${WIDTH:-160}
ref_spp=${REF_SPP:-1024}
threads=()
[[ -n "${THREADS:-}" ]] && threads=(--threads "$THREADS")
[[ -n "${HEIGHT:-}" ]] && threads+=(--height "$HEIGHT")

if [[ ! -x "$bin" ]]; then
    (cd "$root" && cargo build --release --quiet)
fi
mkdir -p "$out"

scenes=("$root"/scenes/*.glb)
helmet="$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"
if [[ -n "${SCENES:-}" ]]; then
    read -r -a scenes <<<"$SCENES"
elif [[ -f "$helmet" ]]; then
    scenes+=("$helmet")
else
    echo "quality-table: $helmet not found (set SATRENDER_MODELS); skipping DamagedHelmet" >&2
fi

# render NAME EXTRA-ARGS...: renders to $out/NAME.exr, prints the render seconds.
render() {
    local name=$1 scene=$2
    shift 2
    local log
    log=$("$bin" render "$scene" -o "$out/$name.exr" --width "$width" "${threads[@]}" "$@" 2>&1) || {
        echo "$log" >&2
        return 1
    }
    # "rendered WxH (...) in 1.234 s: ..."
    sed -n 's/.* in \([0-9.]*\) s:.*/\1/p' <<<"$log" | tail -n 1
}

# metric TABLE KEY: one value from `satrender diff`'s table output.
metric() {
    awk -v k="$2" '$1 == k { print $2 }' <<<"$1"
}

# region TABLE NAME FIELD: tmRMSE of the edge or interior line ("edge N px RMSE a tmRMSE b FLIP c").
region() {
    awk -v k="$2" '$1 == k { print $7 }' <<<"$1"
}

echo "Reference: \`--filter nearest --spp $ref_spp\`; width $width px; $(nproc) CPUs ($(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1))."
echo
echo "| scene | image | RMSE | PSNR dB | relMSE | tmRMSE | tmRMSE edge | tmRMSE interior | FLIP | render s |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
for scene in "${scenes[@]}"; do
    s=$(basename "$scene" .glb)
    ref_time=$(render "$s-ref" "$scene" --filter nearest --spp "$ref_spp" --seed 7 --aov Z,N)
    configs=("default (sat, --aa adaptive, specular AA):" "default --no-specular-aa:--no-specular-aa"
        "sat --aa off:--filter sat --aa off"
        "sat --aa off --no-specular-aa:--filter sat --aa off --no-specular-aa"
        "ewa --aa off:--filter ewa --aa off" "trilinear --aa off:--filter trilinear --aa off"
        "bilinear --aa off:--filter bilinear --aa off" "nearest --aa off:--filter nearest --aa off"
        "nearest-4spp:--filter nearest --spp 4" "nearest-16spp:--filter nearest --spp 16"
        "nearest-64spp:--filter nearest --spp 64")
    for c in "${configs[@]}"; do
        label=${c%%:*}
        read -r -a args <<<"${c#*:}"
        file=$(tr -c 'A-Za-z0-9-' _ <<<"$label")
        t=$(render "$s-$file" "$scene" "${args[@]}")
        d=$("$bin" diff "$out/$s-ref.exr" "$out/$s-$file.exr" --edges-from "$out/$s-ref.exr")
        printf '| %s | %s | %.5f | %.2f | %.5f | %.5f | %.5f | %.5f | %.4f | %s |\n' "$s" "$label" \
            "$(metric "$d" RMSE)" "$(metric "$d" PSNR)" "$(metric "$d" relMSE)" \
            "$(metric "$d" tmRMSE)" "$(region "$d" edge)" "$(region "$d" interior)" \
            "$(metric "$d" FLIP)" "$t"
    done
    printf '| %s | reference (%s spp) | | | | | | | | %s |\n' "$s" "$ref_spp" "$ref_time"
done
