#!/usr/bin/env bash
# Makes the Open Job Description CLI available for tests/farm.rs and prints the path of
# `openjd`: the one on PATH if any, else openjd-cli (PyPI) installed into a venv in the
# cache, ${XDG_CACHE_HOME:-~/.cache}/satrender/openjd-venv (reused between runs; PEP 668
# forbids a system-wide pip install on Debian 12). Debian's python3 has no ensurepip
# without python3-venv: that is installed with apt when missing.
# Used by scripts/test.sh (the README's test command) and .ci/run.
set -euo pipefail

if command -v openjd >/dev/null 2>&1 && openjd --version >/dev/null 2>&1; then
  command -v openjd
  exit 0
fi
venv="${XDG_CACHE_HOME:-$HOME/.cache}/satrender/openjd-venv"
if ! "$venv/bin/openjd" --version >/dev/null 2>&1; then
  if ! command -v python3 >/dev/null 2>&1; then
    echo "openjd.sh: python3 not found: cannot install openjd-cli" >&2
    exit 1
  fi
  if ! python3 -c 'import ensurepip' >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "openjd.sh: installing python3-venv" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq python3-venv >/dev/null
  fi
  echo "openjd.sh: installing openjd-cli into $venv" >&2
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q openjd-cli >&2
fi
echo "$venv/bin/openjd"
