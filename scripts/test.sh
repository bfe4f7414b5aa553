#!/usr/bin/env bash
# The whole test suite: installs what is missing, then runs every test of the crate
# (unit, integration, doc and example builds) against the system Embree, and checks the
# build without Embree.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --all-targets
cargo test --doc
cargo build --no-default-features --all-targets
