#!/usr/bin/env bash
# Quality table: texture filters at one bundle per pixel, and nearest at 4/16/64
# jittered samples per pixel, against a `--filter nearest --spp 1024` reference
# (many jittered point samples with point-sampled textures converge to the true pixel
# average), per scene. Prints a Markdown table: error metrics from `satrender diff`
# and the render time that `satrender render` reports.
#
# usage: scripts/quality-table.sh [OUTDIR]
#   env: SATRENDER   the binary (default: target/release/satrender, built if missing)
#        SATRENDER_MODELS  sample models (default: ../shared/models)
#        WIDTH       image width (default 160; height follows the camera)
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

if [[ ! -x "$bin" ]]; then
    (cd "$root" && cargo build --release --quiet)
fi
mkdir -p "$out"

scenes=("$root"/scenes/*.glb)
helmet="$models/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"
if [[ -f "$helmet" ]]; then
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

echo "Reference: \`--filter nearest --spp $ref_spp\`; width $width px; $(nproc) CPUs ($(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1))."
echo
echo "| scene | image | RMSE | PSNR dB | relMSE | FLIP | render s |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: |"
for scene in "${scenes[@]}"; do
    s=$(basename "$scene" .glb)
    ref_time=$(render "$s-ref" "$scene" --filter nearest --spp "$ref_spp" --seed 7)
    configs=("sat:--filter sat" "ewa:--filter ewa" "trilinear:--filter trilinear"
        "bilinear:--filter bilinear" "nearest:--filter nearest"
        "nearest-4spp:--filter nearest --spp 4" "nearest-16spp:--filter nearest --spp 16"
        "nearest-64spp:--filter nearest --spp 64")
    for c in "${configs[@]}"; do
        label=${c%%:*}
        read -r -a args <<<"${c#*:}"
        t=$(render "$s-$label" "$scene" "${args[@]}")
        d=$("$bin" diff "$out/$s-ref.exr" "$out/$s-$label.exr")
        printf '| %s | %s | %.5f | %.2f | %.5f | %.4f | %s |\n' "$s" "$label" \
            "$(metric "$d" RMSE)" "$(metric "$d" PSNR)" "$(metric "$d" relMSE)" \
            "$(metric "$d" FLIP)" "$t"
    done
    printf '| %s | reference (%s spp) | | | | | %s |\n' "$s" "$ref_spp" "$ref_time"
done
