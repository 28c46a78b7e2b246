#!/usr/bin/env bash
# gpu-pack.sh: build and pack what scripts/gpu-check.sh needs on a machine with a GPU and no Rust
# toolchain (docs/GPU-CHECK.md): one folder, default target/gpu-pack (ignored by git; carry it).
#
# It builds (cargo, release profile) the `rotorsweep` binary, the integration-test binary
# (`cargo test --release --no-run`; whether a GPU test skips is decided when it runs, and
# gpu-check.sh runs them with ROTORSWEEP_GPU=require) and the ensemble bench (`cargo bench --bench
# ensemble --no-run`), then copies into the folder:
#   gpu-check.sh               this repository's scripts/gpu-check.sh
#   bin/rotorsweep, bin/tests, bin/bench-ensemble   the three binaries (stripped when `strip` is there)
#   sweeps/*.json              the sweep and model files (the tests and validate read them)
#   gpu-tests.txt              the GPU tests (`module::function`, those calling common::skip::gpu)
#   lib/                       this machine's Vulkan loader and libglvnd, used there only when
#                              that machine has no libvulkan.so.1
#   PACK.txt                   commit, build date, sizes and SHA-256 of the binaries
# An existing folder is replaced only if it is an earlier pack (it holds PACK.txt).
#
# Usage: scripts/gpu-pack.sh [DIR]        (CARGO, CARGO_TARGET_DIR as for cargo; e.g. `nice -n 10`)
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
dest="${1:-$root/target/gpu-pack}"
cargo="${CARGO:-cargo}"

# The executable of the artifact whose target is named $1 in cargo's JSON messages on stdin.
executable() {
  grep '"reason":"compiler-artifact"' | grep "\"name\":\"$1\"" | grep -o '"executable":"[^"]*"' | tail -1 | sed 's/^"executable":"//; s/"$//'
}

echo "gpu-pack: building (release)" >&2
$cargo build --release
tests=$($cargo test --release --no-run --message-format=json | executable integration)
bench=$($cargo bench --bench ensemble --no-run --message-format=json | executable ensemble)
rs="${CARGO_TARGET_DIR:-$root/target}/release/rotorsweep"
for f in "$rs" "$tests" "$bench"; do
  [ -n "$f" ] && [ -x "$f" ] || { echo "gpu-pack: a binary was not built (${f:-no path in the output of cargo})" >&2; exit 1; }
done

if [ -e "$dest" ]; then
  [ -f "$dest/PACK.txt" ] || { echo "gpu-pack: $dest exists and is not an earlier pack (no PACK.txt): not replaced" >&2; exit 2; }
  rm -rf "$dest"
fi
mkdir -p "$dest/bin" "$dest/sweeps" "$dest/lib"
cp scripts/gpu-check.sh "$dest/"
cp "$rs" "$dest/bin/rotorsweep"
cp "$tests" "$dest/bin/tests"
cp "$bench" "$dest/bin/bench-ensemble"
# Symbols only name functions in a backtrace; without them the three binaries weigh half as much.
if command -v strip >/dev/null 2>&1; then
  strip "$dest"/bin/*
fi
cp sweeps/*.json "$dest/sweeps/"
# The GPU tests: every test whose first statement is `if crate::common::skip::gpu() {` (as
# scripts/gpu-check.sh finds them), without gpu-check's own test.
for f in tests/*.rs tests/*/*.rs; do
  m=${f#tests/}
  m=${m%.rs}
  m=${m%/mod}
  case "$m" in common | common/*) continue ;; esac
  awk -v m="${m//\//::}" 'match($0, /^[ \t]*(pub[^ ]* )?fn [A-Za-z0-9_]+/) { n = substr($0, RSTART, RLENGTH); sub(/.*fn /, "", n) }
    /^[ \t]*if crate::common::skip::gpu\(\) \{/ { print m "::" n }' "$f"
done | grep -v '^gpu_check::' >"$dest/gpu-tests.txt"
# The Vulkan loader and libglvnd of this machine (Debian's libvulkan1, libglvnd0, libegl1, ...),
# for a machine whose driver is mounted without them.
ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
for l in libvulkan.so.1 libGLdispatch.so.0 libGLX.so.0 libEGL.so.1 libOpenGL.so.0 libGL.so.1; do
  p=$($ldconfig -p 2>/dev/null | grep -F "$l " | grep -m1 -o '=> .*' | sed 's/^=> //' || true)
  [ -n "$p" ] && cp -L "$p" "$dest/lib/$l"
done
{
  echo "commit: $(git rev-parse HEAD 2>/dev/null || echo ?)$(git diff --quiet HEAD 2>/dev/null || echo ' (with uncommitted changes)')"
  echo "built: $(date -u '+%Y-%m-%d %H:%M:%S UTC') on $(uname -srm), $(rustc --version 2>/dev/null || echo rustc ?)"
  echo "gpu tests: $(wc -l <"$dest/gpu-tests.txt")"
  (cd "$dest" && for f in bin/* lib/*; do [ -f "$f" ] && echo "$(sha256sum "$f" | cut -c1-16)  $(du -k "$f" | cut -f1) KiB  $f"; done)
} >"$dest/PACK.txt"
cat "$dest/PACK.txt" >&2
echo "gpu-pack: $(du -sh "$dest" | cut -f1) in $dest; run there: bash ${dest#"$root"/}/gpu-check.sh" >&2
