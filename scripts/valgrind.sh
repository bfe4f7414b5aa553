#!/usr/bin/env bash
# Memcheck over the Embree wrapper: its unit tests (`cargo test --lib embree`), any
# integration test file named tests/embree*.rs, and one small render through the
# Embree backend. Clean means: no memcheck error and no definite/indirect leak, apart
# from the documented Embree/TBB suppressions in scripts/valgrind.supp.
#
# Usage: scripts/valgrind.sh            (logs in target/valgrind/, exit 1 on any error)
# Env:   VALGRIND_EXTRA="--gen-suppressions=all"  extra memcheck flags
#        VALGRIND_BACKEND=bvh                     backend of the render (default embree)
#
# Not part of `cargo test`: memcheck runs ~50x slower than native.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v valgrind >/dev/null 2>&1; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq valgrind >/dev/null
fi

logs=target/valgrind
rm -rf "$logs"
mkdir -p "$logs"
# TBB and rayon worker counts stay small so traces stay readable and runs short.
export RAYON_NUM_THREADS=2
memcheck=(valgrind --tool=memcheck --error-exitcode=99 --track-origins=yes
  --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect
  --suppressions=scripts/valgrind.supp --num-callers=40 ${VALGRIND_EXTRA:-})

# Test executables, as cargo names them ("Executable <what> (<path>)").
executables() {
  cargo test --no-run "$@" 2>&1 | sed -n 's/^ *Executable .*(\(.*\))$/\1/p'
}

# Memcheck's verdict is its own: --error-exitcode=99 marks memory errors and leaks.
# Any other non-zero exit is the program's: under valgrind a few Embree/FP tests fail
# for reasons that are not memory errors (valgrind ignores the MXCSR FTZ/DAZ bits, and
# emulates rcp/rsqrt more precisely than the CPU, so Embree's t values move by an
# ulp); those are listed, not counted.
failed=0
run() { # name, command...
  local name=$1
  shift
  echo "== memcheck: $name"
  local rc=0
  "${memcheck[@]}" --log-file="$logs/$name.log" "$@" >"$logs/$name.out" 2>&1 || rc=$?
  grep -h -E 'ERROR SUMMARY|definitely lost|indirectly lost|possibly lost' "$logs/$name.log" | sed 's/^==[0-9]*== /   /'
  if [ "$rc" -eq 99 ]; then
    echo "   MEMORY ERRORS: see $logs/$name.log"
    failed=1
  elif [ "$rc" -ne 0 ]; then
    echo "   memcheck clean; the program itself exited $rc under valgrind:"
    grep -h -E '^test result|^    [a-z_:0-9]+$' "$logs/$name.out" | sed 's/^/   /' || true
  else
    echo "   clean"
  fi
}

lib=$(executables --lib | head -1)
run lib-embree "$lib" embree --test-threads=1
for t in tests/embree*.rs; do
  [ -e "$t" ] || continue
  name=$(basename "$t" .rs)
  exe=$(executables --test "$name" | head -1)
  run "test-$name" "$exe" --test-threads=1
done

# One small render of the corpus's valid textured quad on the Embree backend.
scene=$logs/scene
SATRENDER_CORPUS_DUMP=$scene SATRENDER_CORPUS_ONLY=baseline_glb \
  cargo test -q --test hostile_inputs -- --ignored dump_corpus >/dev/null
cargo build -q --bin satrender
run render-embree target/debug/satrender render "$scene/baseline_glb/baseline.glb" \
  -o "$logs/render.exr" --width 24 --height 16 --backend "${VALGRIND_BACKEND:-embree}"

echo
grep -H 'ERROR SUMMARY' "$logs"/*.log | sed "s|$logs/||; s/==[0-9]*== //"
exit $failed
