#!/usr/bin/env bash
# Installs what satrender needs on Debian 12 or 13 (only what is missing):
# Embree (libembree-dev: 3.13 on Debian 12, 4.x on Debian 13) and libclang for bindgen.
set -euo pipefail

missing=()
if [ ! -e /usr/include/embree4/rtcore.h ] && [ ! -e /usr/include/embree3/rtcore.h ] && [ -z "${EMBREE_DIR:-}" ]; then
  missing+=(libembree-dev)
fi
# bindgen loads libclang.so itself (not libclang-cpp, which some images ship alone).
if [ -z "${LIBCLANG_PATH:-}" ] && ! ls /usr/lib/llvm-*/lib/libclang.so* /usr/lib/*/libclang-[0-9]*.so* >/dev/null 2>&1; then
  missing+=(libclang-dev)
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "satrender: cargo not found; install Rust (https://rustup.rs) first" >&2
  exit 1
fi
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "satrender: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi
