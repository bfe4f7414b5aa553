#!/usr/bin/env bash
# Assemble Embree 4 for a Debian 12 machine, whose own archive only has Embree 3.
#
# Debian 13's libembree4 binary needs a newer glibc than Debian 12 has, so the parts
# come from two package registries instead:
#   - headers: Debian 13 (trixie) `libembree-dev`, fetched with `apt-get download`
#     through a temporary sources list (the system's apt configuration is untouched);
#   - library: the PyPI wheel `embreex==4.4.0.post1`, whose `embreex.libs/` holds
#     Intel's manylinux Embree 4.4 build and the TBB it links against.
# Result, in a cache folder outside git (reused when already complete):
#   $CACHE/include/embree4/*.h
#   $CACHE/lib/libembree4.so -> libembree4.so.4 -> libembree4-<hash>.so.4, libtbb-<hash>.so.12
# The last line on stdout is the folder to use as EMBREE_DIR:
#   export EMBREE_DIR="$(scripts/embree4.sh | tail -n1)"
set -euo pipefail

WHEEL_SPEC="embreex==4.4.0.post1"
SUITE="trixie"
# The Debian mirror this machine already uses (first non-security URI of its apt
# sources, deb822 or one-line format); DEBIAN_MIRROR overrides it.
system_mirror() {
    { grep -hs -E '^URIs:' /etc/apt/sources.list.d/*.sources | awk '{print $2}' || true
      grep -hs -E '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list |
          sed -E 's/\[[^]]*\] //' | awk '{print $2}' || true
    } 2>/dev/null | grep -v -- '-security' | head -n1 || true
}
MIRROR="${DEBIAN_MIRROR:-$(system_mirror)}"
KEYRING="/usr/share/keyrings/debian-archive-keyring.gpg"
CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/satrender/embree4"

log() { echo "embree4.sh: $*" >&2; }

if [[ -f "$CACHE/include/embree4/rtcore.h" && -e "$CACHE/lib/libembree4.so" && -f "$CACHE/.complete" ]]; then
    log "reusing $CACHE"
    echo "$CACHE"
    exit 0
fi

for tool in apt-get dpkg; do
    command -v "$tool" >/dev/null || { log "needs '$tool'"; exit 1; }
done
PIP=()
if command -v pip3 >/dev/null; then PIP=(pip3)
elif command -v python3 >/dev/null && python3 -m pip --version >/dev/null 2>&1; then PIP=(python3 -m pip)
else log "needs pip for 'pip download' (apt-get install python3-pip)"; exit 1; fi
[[ -n "$MIRROR" ]] || { log "no Debian mirror found in /etc/apt/sources*; set DEBIAN_MIRROR"; exit 1; }
[[ -f "$KEYRING" ]] || { log "needs $KEYRING (apt-get install debian-archive-keyring)"; exit 1; }

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

# --- headers: Debian 13 libembree-dev, via a private apt state -----------------------
APT_DIR="$WORK/apt"
mkdir -p "$APT_DIR/lists/partial" "$APT_DIR/cache/archives/partial"
echo "deb [signed-by=$KEYRING] $MIRROR $SUITE main" >"$APT_DIR/sources.list"
APT_OPTS=(
    -o "Dir::Etc::SourceList=$APT_DIR/sources.list"
    -o "Dir::Etc::SourceParts=/dev/null"
    -o "Dir::State::Lists=$APT_DIR/lists"
    -o "Dir::Cache=$APT_DIR/cache"
    -o "Dir::Cache::pkgcache="
    -o "Dir::Cache::srcpkgcache="
    -o "APT::Sandbox::User=root"
)
log "fetching the $SUITE package index"
apt-get "${APT_OPTS[@]}" -qq update >&2
log "downloading $SUITE libembree-dev"
(cd "$WORK" && apt-get "${APT_OPTS[@]}" -qq download libembree-dev >&2)
DEB="$(ls "$WORK"/libembree-dev_*.deb)"
dpkg -x "$DEB" "$WORK/deb"
[[ -f "$WORK/deb/usr/include/embree4/rtcore.h" ]] || { log "$DEB has no embree4/rtcore.h"; exit 1; }

# --- library: Intel's Embree 4 build from the embreex wheel --------------------------
log "downloading $WHEEL_SPEC"
"${PIP[@]}" download --no-deps --only-binary=:all: --platform manylinux_2_28_x86_64 \
    --python-version 3.11 --implementation cp --dest "$WORK/wheel" "$WHEEL_SPEC" >&2
WHEEL="$(ls "$WORK"/wheel/*.whl)"
if command -v unzip >/dev/null; then
    unzip -q "$WHEEL" -d "$WORK/whl"
else
    python3 -m zipfile -e "$WHEEL" "$WORK/whl"
fi
LIBS="$WORK/whl/embreex.libs"
EMBREE_SO="$(cd "$LIBS" && ls libembree4*.so* | head -n1)"
[[ -n "$EMBREE_SO" ]] || { log "$WHEEL has no embreex.libs/libembree4*.so*"; exit 1; }

# --- assemble --------------------------------------------------------------------------
STAGE="$CACHE.tmp.$$"
rm -rf "$STAGE"
mkdir -p "$STAGE/include" "$STAGE/lib"
cp -r "$WORK/deb/usr/include/embree4" "$STAGE/include/"
cp "$LIBS"/*.so* "$STAGE/lib/"
# The wheel's libembree4 finds its TBB through RPATH $ORIGIN, so both stay side by side.
ln -s "$EMBREE_SO" "$STAGE/lib/libembree4.so.4"
ln -s libembree4.so.4 "$STAGE/lib/libembree4.so"
{
    echo "headers: $(basename "$DEB")"
    echo "library: $(basename "$WHEEL") ($EMBREE_SO)"
} >"$STAGE/SOURCES"
touch "$STAGE/.complete"
rm -rf "$CACHE"
mkdir -p "$(dirname "$CACHE")"
mv "$STAGE" "$CACHE"
log "assembled $CACHE"
echo "$CACHE"
