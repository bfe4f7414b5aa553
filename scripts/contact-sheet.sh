#!/usr/bin/env bash
# Renders every Khronos feature model in ../shared/models/features (or $SATRENDER_MODELS/features)
# to docs/contact-sheet/NAME.png and writes docs/contact-sheet.md: each render next to the model's
# reference screenshot (linked from the shared folder, not copied) and the warnings satrender printed.
# Usage: scripts/contact-sheet.sh [path/to/satrender]   (default: target/release/satrender)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/satrender}
models=${SATRENDER_MODELS:-../shared/models}/features
if [ ! -d "$models" ]; then
  echo "contact-sheet: no feature models at $models (set SATRENDER_MODELS); nothing done" >&2
  exit 0
fi
out=docs/contact-sheet
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
md=docs/contact-sheet.md
{
  echo "# Feature models: satrender next to the Khronos screenshots"
  echo
  echo "Made by \`scripts/contact-sheet.sh\` (320 px wide, default camera and lighting, \`--time 0\`)."
  echo "Reference screenshots are linked from \`../shared/models/features/\` (not part of the repository)."
  echo
  echo "| model | satrender | reference | satrender's messages |"
  echo "| --- | --- | --- | --- |"
} > "$md"
for dir in "$models"/*/; do
  name=$(basename "$dir")
  file=$(ls "$dir"glTF-Binary/*.glb "$dir"glTF/*.gltf 2>/dev/null | head -n 1 || true)
  [ -n "$file" ] || continue
  shot=$(ls "$dir"screenshot/screenshot.{png,jpg,gif} 2>/dev/null | head -n 1 || true)
  log="$tmp/$name.log"
  if "$bin" render "$file" -o "$tmp/$name.exr" --preview "$out/$name.png" --width 320 >"$log" 2>&1; then
    img="![$name](contact-sheet/$name.png)"
  else
    img="(failed)"
  fi
  msgs=$(grep -o 'warning: .*\|error: .*' "$log" | sed "s|$models/||g; s/|/\\\\|/g" | tr '\n' ' ' || true)
  ref=""
  [ -n "$shot" ] && ref="![ref](../../shared/models/features/$name/screenshot/$(basename "$shot"))"
  echo "| $name | $img | $ref | ${msgs:-none} |" >> "$md"
done
echo "wrote $md"
