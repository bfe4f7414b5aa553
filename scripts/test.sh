#!/usr/bin/env bash
# The whole test suite: installs what is missing, then runs every test of the crate
# (unit, integration, doc and example builds) against the system Embree, and checks the
# build without Embree. tests/farm.rs runs the OpenJD template with `openjd` (installed by
# scripts/openjd.sh when missing; without it, that test prints SKIPPED and passes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
if OPENJD=$(scripts/openjd.sh); then
  export OPENJD
else
  echo "test.sh: warning: openjd-cli could not be installed; the OpenJD farm test will be skipped" >&2
fi
cargo test --all-targets
cargo test --doc
cargo build --no-default-features --all-targets
