#!/usr/bin/env bash
# Builds and runs satrender's Embree tests against Embree 4 (assembled by embree4.sh),
# in a target directory of its own so the default Embree 3 build is not invalidated.
#   scripts/test-embree4.sh            # integration + unit tests of the Embree code
#   scripts/test-embree4.sh -- --nocapture   (extra args go to the test binaries)
set -euo pipefail
cd "$(dirname "$0")/.."

EMBREE_DIR="$(scripts/embree4.sh | tail -n1)"
export EMBREE_DIR
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/embree4}"
echo "test-embree4.sh: EMBREE_DIR=$EMBREE_DIR CARGO_TARGET_DIR=$CARGO_TARGET_DIR" >&2

extra=()
if [[ "${1:-}" == "--" ]]; then shift; extra=("$@"); fi

# The build links with an rpath to $EMBREE_DIR/lib, so no LD_LIBRARY_PATH is needed.
cargo test --test embree -- "${extra[@]}"
cargo test --lib -- embree "${extra[@]}"
