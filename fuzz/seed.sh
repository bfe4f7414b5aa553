#!/usr/bin/env bash
# Seeds fuzz/corpus/load_gltf with every opened file of the hostile-input corpus
# (tests/corpus/) up to 1 MiB, named after its case. libFuzzer adds what it finds.
set -euo pipefail
cd "$(dirname "$0")/.."
dump=$(mktemp -d)
trap 'rm -rf "$dump"' EXIT
SATRENDER_CORPUS_DUMP=$dump cargo test -q --test hostile_inputs -- --ignored dump_corpus >/dev/null
mkdir -p fuzz/corpus/load_gltf
for case in "$dump"/*/; do
  name=$(basename "$case")
  # The opened file is the .glb/.gltf of the case.
  for f in "$case"*.glb "$case"*.gltf; do
    [ -f "$f" ] || continue
    [ "$(stat -c %s "$f")" -le 1048576 ] || continue
    cp "$f" "fuzz/corpus/load_gltf/$name-$(basename "$f")"
  done
done
echo "seeded $(ls fuzz/corpus/load_gltf | wc -l) files into fuzz/corpus/load_gltf"
