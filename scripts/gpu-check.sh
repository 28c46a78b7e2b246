#!/usr/bin/env bash
# gpu-check.sh: the one-call hardware-GPU check of rotorsweep (issue 23, docs/GPU-CHECK.md).
#
# Runs, on a machine with a GPU and no Rust toolchain, from prebuilt binaries (a folder made by
# scripts/gpu-pack.sh): the machine's driver and Vulkan loader, `rotorsweep adapters`, every GPU
# test of the integration-test binary (one process each), `rotorsweep validate
# sweeps/paper-psi.json --backend gpu` (f32, then f64), and the ensemble bench with
# ROTORSWEEP_PEAK_GFLOPS; and writes ONE report file, gpu-check-report.md, into the output folder
# ($OUT when set, else ./gpu-check-report): date, adapter, and for each step its command, exit
# code, wall time and the tail of its output, appended as each step ends (a kill keeps what ran).
#
# Every step has its own timeout, and all of them share a budget (default 480 s, 8 minutes), so a
# hang costs one step, never the rest; a failed step is recorded and the next one runs. The exit
# code is 0 when every step passed, 1 when any failed, timed out or was skipped for lack of budget
# (2 on bad arguments).
#
# --quick (the integration test tests/gpu_check.rs, lavapipe in CI): two short GPU tests,
# validate sweeps/smoke.json with one sample in f32 only, the bench on one point for 8 steps.
#
# Usage: gpu-check.sh [--quick] [--out DIR] [--pack DIR] [--rotorsweep BIN] [--tests BIN]
#                     [--bench BIN|none] [--repo DIR] [--peak-gflops G] [--budget S] [--tail N]
#                     [--timeout-scale F]   (every step's timeout times F: slow adapters)
set -u

usage() { sed -n '2,/^[^#]/p' "$0" | sed '$d; s/^# \{0,1\}//'; }

here=$(cd "$(dirname "$0")" && pwd)
quick=0 out="" pack="" rs="" tests="" bench="" repo="" peak="${ROTORSWEEP_PEAK_GFLOPS:-}" budget="" tail_lines=60 scale=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --out) out="${2:?--out needs a folder}"; shift ;;
    --pack) pack="${2:?--pack needs a folder}"; shift ;;
    --rotorsweep) rs="${2:?}"; shift ;;
    --tests) tests="${2:?}"; shift ;;
    --bench) bench="${2:?}"; shift ;;
    --repo) repo="${2:?}"; shift ;;
    --peak-gflops) peak="${2:?}"; shift ;;
    --budget) budget="${2:?}"; shift ;;
    --tail) tail_lines="${2:?}"; shift ;;
    --timeout-scale) scale="${2:?}"; shift ;;
    -h | --help) usage; exit 0 ;;
    *) echo "gpu-check.sh: unknown argument $1 (--help)" >&2; exit 2 ;;
  esac
  shift
done

# The binaries: a pack folder (this script's own when it holds bin/rotorsweep), or given one by one.
[ -z "$pack" ] && [ -x "$here/bin/rotorsweep" ] && pack="$here"
# From the repository with no binary named: the pack gpu-pack.sh made there.
[ -z "$pack$rs$tests" ] && [ -x "$here/../target/gpu-pack/bin/rotorsweep" ] && pack="$here/../target/gpu-pack"
if [ -n "$pack" ]; then
  pack=$(cd "$pack" && pwd) || exit 2
  rs="${rs:-$pack/bin/rotorsweep}" tests="${tests:-$pack/bin/tests}" bench="${bench:-$pack/bin/bench-ensemble}"
  repo="${repo:-$pack}"
fi
# Without a pack: the repository this script sits in (its sweeps/ and tests/).
repo="${repo:-$(cd "$here/.." && pwd)}"
for v in rs tests; do
  if [ -z "${!v}" ] || [ ! -x "${!v}" ]; then
    echo "gpu-check.sh: no executable ${v/rs/rotorsweep} binary (${!v:-not given}): give --pack DIR or --$([ $v = rs ] && echo rotorsweep || echo tests) BIN" >&2
    exit 2
  fi
done
[ -n "$bench" ] || bench=none
if [ "$bench" != none ] && [ ! -x "$bench" ]; then
  echo "gpu-check.sh: --bench $bench is not executable (or give --bench none)" >&2
  exit 2
fi
[ -f "$repo/sweeps/paper-psi.json" ] || { echo "gpu-check.sh: $repo/sweeps/paper-psi.json not found (--repo DIR)" >&2; exit 2; }
rs=$(cd "$(dirname "$rs")" && pwd)/$(basename "$rs")
tests=$(cd "$(dirname "$tests")" && pwd)/$(basename "$tests")
[ "$bench" = none ] || bench=$(cd "$(dirname "$bench")" && pwd)/$(basename "$bench")

out="${out:-${OUT:-./gpu-check-report}}"
mkdir -p "$out" || exit 2
out=$(cd "$out" && pwd)
report="$out/gpu-check-report.md"
work=$(mktemp -d "${TMPDIR:-/tmp}/gpu-check.XXXXXX") || exit 2
trap 'rm -rf "$work"' EXIT
# Scratch of the tests and rotorsweep (temp files, Mesa's shader cache stays where it is).
export TMPDIR="$work"
# Mesa's window-system probe complains on every process without it (no display is used).
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  mkdir -m 700 "$work/xdg" && export XDG_RUNTIME_DIR="$work/xdg"
fi

if [ "$quick" = 1 ]; then
  budget="${budget:-240}"
else
  budget="${budget:-480}"
fi
start=$(date +%s)
deadline=$((start + budget))
failed=0
summary=()

# The GPU tests: `module::function` of every test in tests/ whose first statement is the GPU skip
# rule's `if crate::common::skip::gpu() {` (tests/common/skip.rs; the pack stores the list as
# gpu-tests.txt), without this check's own test (it would recurse).
gpu_tests() {
  if [ -f "$repo/gpu-tests.txt" ]; then
    grep -v '^\s*\(#\|$\)' "$repo/gpu-tests.txt"
  else
    for f in "$repo"/tests/*.rs "$repo"/tests/*/*.rs; do
      m=${f#"$repo"/tests/}
      m=${m%.rs}
      m=${m%/mod}
      case "$m" in common | common/*) continue ;; esac
      awk -v m="${m//\//::}" 'match($0, /^[ \t]*(pub[^ ]* )?fn [A-Za-z0-9_]+/) { n = substr($0, RSTART, RLENGTH); sub(/.*fn /, "", n) }
        /^[ \t]*if crate::common::skip::gpu\(\) \{/ { print m "::" n }' "$f"
    done
  fi | grep -v '^gpu_check::'
}

# Apply the loader and driver fallbacks of the machine (see docs/GPU-CHECK.md) and describe it.
environment() {
  echo "host: $(uname -srm)"
  [ -r /etc/os-release ] && echo "os: $(. /etc/os-release && echo "${PRETTY_NAME:-?}")"
  echo "cpus: $(nproc 2>/dev/null || echo ?)"
  if command -v nvidia-smi >/dev/null 2>&1; then
    nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv 2>&1 | head -5
  else
    echo "nvidia-smi: not on the PATH"
  fi
  echo "vulkan loader: $($ldconfig -p 2>/dev/null | grep -o 'libvulkan.so.1 .*' | head -1 || true)"
  [ -n "${LD_LIBRARY_PATH:-}" ] && echo "LD_LIBRARY_PATH=$LD_LIBRARY_PATH"
  for d in /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d /usr/local/nvidia/share/vulkan/icd.d; do
    [ -d "$d" ] && echo "ICD files in $d: $(ls "$d" 2>/dev/null | tr '\n' ' ')"
  done
  [ -n "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ] && echo "VK_DRIVER_FILES=${VK_DRIVER_FILES:-} VK_ICD_FILENAMES=${VK_ICD_FILENAMES:-}"
  echo "ROTORSWEEP_GPU=$ROTORSWEEP_GPU GALLIVM_PERF=$GALLIVM_PERF WGPU_BACKEND=${WGPU_BACKEND:-} WGPU_ADAPTER_NAME=${WGPU_ADAPTER_NAME:-}"
  [ -f "$repo/PACK.txt" ] && { echo "pack:"; sed 's/^/  /' "$repo/PACK.txt"; }
  return 0
}

# Loader fallback: without a system libvulkan.so.1, the pack's (from the build machine).
ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
if ! $ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1' && [ -e "$repo/lib/libvulkan.so.1" ]; then
  export LD_LIBRARY_PATH="$repo/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  fallback_note="no system libvulkan.so.1: using the pack's lib/ (LD_LIBRARY_PATH)"
fi
# Driver fallback: NVIDIA's ICD file outside the loader's search path (container mounts).
nv_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ] && [ -f "$nv_icd" ] &&
  ! ls /usr/share/vulkan/icd.d/nvidia* /etc/vulkan/icd.d/nvidia* >/dev/null 2>&1; then
  export VK_DRIVER_FILES="$nv_icd"
  egl=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  [ -f "$egl" ] && export __EGL_VENDOR_LIBRARY_FILENAMES="$egl"
  fallback_note="${fallback_note:+$fallback_note; }NVIDIA ICD only under /usr/local/nvidia: VK_DRIVER_FILES=$nv_icd"
fi
# A missing adapter fails every GPU step (never a skip); lavapipe compiles its kernels without
# LLVM's optimization passes (same arithmetic, minutes faster; real GPUs ignore it).
export ROTORSWEEP_GPU=require
export GALLIVM_PERF="${GALLIVM_PERF:-nopt}"
export ROTORSWEEP_BIN="$rs" ROTORSWEEP_REPO="$repo"

secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

# step NAME TIMEOUT_S CHECK COMMAND...: run COMMAND under `timeout` (cut to the budget left), time
# it, and append its section to the report. CHECK is `rc` (exit 0 passes), `test` (exit 0,
# libtest's "1 passed" and no `SKIPPED` line: a filter that matched no test fails, and so would a
# skipped test, which libtest counts as passed; none skips here, under ROTORSWEEP_GPU=require) or
# `fn` (COMMAND is a function of this script, run without a timeout).
step() {
  local name="$1" limit="$2" check="$3"
  shift 3
  local now left log="$work/step.log" rc verdict t0 t1 wall
  now=$(date +%s)
  left=$((deadline - now))
  if [ "$left" -lt 5 ]; then
    failed=1
    summary+=("| $name | – | – | SKIPPED (budget of ${budget} s spent) |")
    printf '\n## %s: SKIPPED (budget of %s s spent)\n\n```\n%s\n```\n' "$name" "$budget" "$*" >>"$report"
    return
  fi
  limit=$(awk -v l="$limit" -v f="$scale" 'BEGIN { printf "%d", l * f + 0.5 }')
  [ "$limit" -gt "$left" ] && limit=$left
  t0=$(date +%s.%N)
  if [ "$check" = fn ]; then
    "$@" >"$log" 2>&1 </dev/null
  else
    timeout -k 10 "$limit" "$@" >"$log" 2>&1 </dev/null
  fi
  rc=$?
  t1=$(date +%s.%N)
  wall=$(secs "$t0" "$t1")
  if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
    verdict="TIMEOUT after ${limit} s"
  elif [ "$rc" != 0 ]; then
    verdict="FAIL"
  elif [ "$check" = test ] && ! grep -q 'test result: ok. 1 passed' "$log"; then
    verdict="FAIL (no test ran: $(grep -o 'test result: .*' "$log" | head -1))"
  elif [ "$check" = test ] && grep -q '^SKIPPED ' "$log"; then
    verdict="FAIL ($(grep -m1 '^SKIPPED ' "$log" | cut -c1-200))"
  else
    verdict="PASS"
  fi
  [ "$verdict" = PASS ] || failed=1
  summary+=("| $name | $rc | $wall | $verdict |")
  {
    printf '\n## %s: %s\n\n' "$name" "$verdict"
    printf -- '- command: `%s`\n- exit code: %s\n- wall time: %s s (timeout %s s)\n' "$*" "$rc" "$wall" "$limit"
    printf -- '- output: %s lines, the last %s:\n\n```\n' "$(wc -l <"$log")" "$tail_lines"
    tail -n "$tail_lines" "$log" | cut -c1-400
    printf '```\n'
  } >>"$report"
  echo "gpu-check: $name: $verdict ($wall s)" >&2
}

mode=$([ "$quick" = 1 ] && echo quick || echo full)
{
  echo "# rotorsweep GPU check ($mode)"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "- host: $(hostname 2>/dev/null || echo ?)"
  echo "- binaries: rotorsweep \`$rs\`, tests \`$tests\`, bench \`$bench\`"
  echo "- budget: $budget s, step timeouts x $scale; report: \`$report\`"
  [ -n "${fallback_note:-}" ] && echo "- fallback: $fallback_note"
} >"$report"

step environment 30 fn environment
step adapters 60 rc "$rs" adapters
adapter=$(grep '^\* ' "$work/step.log" 2>/dev/null | head -1 | sed 's/^\* //')
echo "gpu-check: adapter: ${adapter:-none}" >&2
printf '\n**Adapter `run` uses:** %s\n' "${adapter:-none found}" >>"$report"
if [[ "$adapter" == *", Cpu,"* ]]; then
  printf '\n**Note:** a software (CPU) adapter: no hardware GPU was found or chosen (see environment; `WGPU_ADAPTER_NAME` selects one).\n' >>"$report"
  echo "gpu-check: note: the adapter is a software one" >&2
fi

if [ -z "$peak" ]; then
  # FP32 (non-tensor) peaks from NVIDIA's data sheets [GFLOP/s].
  case "$adapter" in
    *H100*PCIe*) peak=51200 ;;
    *H100*NVL*) peak=60000 ;;
    *H100* | *H200* | *GH200*) peak=66900 ;;
    *A100*) peak=19500 ;;
  esac
  [ -n "$peak" ] && peak_note="from the adapter's name (NVIDIA data sheet, FP32 non-tensor)"
fi

if [ "$quick" = 1 ]; then
  names=(gpu::smoke_kernel_matches_cpu sweep::wgsl_kernel_refuses_unless_asked_for)
else
  mapfile -t names < <(gpu_tests)
  [ ${#names[@]} -gt 0 ] || { failed=1; summary+=("| GPU tests | – | – | FAIL (no GPU test found in $repo) |"); }
fi
for t in "${names[@]}"; do
  step "test $t" $([ "$quick" = 1 ] && echo 120 || echo 150) test "$tests" --exact "$t" --nocapture --test-threads 1
done

psi="$repo/sweeps/paper-psi.json"
if [ "$quick" = 1 ]; then
  # smoke.json's 256 steps a revolution: one point in about 30 s on lavapipe (paper-psi.json's
  # 512 take 65 s there: lavapipe takes ~14 ms a step for a single trajectory).
  step "validate f32" 150 rc "$rs" validate "$repo/sweeps/smoke.json" --backend gpu --precision f32 --samples 1
else
  step "validate f32" 150 rc "$rs" validate "$psi" --backend gpu --precision f32 --samples 3
fi

if [ "$bench" = none ]; then
  summary+=("| bench | – | – | not run (--bench none) |")
  printf '\n## bench: not run (--bench none)\n' >>"$report"
else
  if [ "$quick" = 1 ]; then
    sizes="${ROTORSWEEP_BENCH_SIZES:-1}" steps="${ROTORSWEEP_BENCH_STEPS:-8}"
  elif [[ "$adapter" == *", Cpu,"* ]]; then
    # A software adapter: the bench's own sizes for it (up to 512 points, 64 steps).
    sizes="${ROTORSWEEP_BENCH_SIZES:-}" steps="${ROTORSWEEP_BENCH_STEPS:-}"
  else
    # 256 steps a trajectory (the bench's own default on hardware is 1024): the CPU rows at
    # 16384 points then take about a minute on 16 cores instead of four.
    sizes="${ROTORSWEEP_BENCH_SIZES:-1,64,1024,16384,100000}" steps="${ROTORSWEEP_BENCH_STEPS:-256}"
  fi
  printf '\n**Peak FP32 for the bench:** %s\n' "${peak:+$peak GFLOP/s ${peak_note:-(given)}}${peak:-unknown (no % of peak column; give --peak-gflops)}" >>"$report"
  step bench 240 rc env ${peak:+ROTORSWEEP_PEAK_GFLOPS=$peak} ${sizes:+ROTORSWEEP_BENCH_SIZES=$sizes} ${steps:+ROTORSWEEP_BENCH_STEPS=$steps} "$bench"
fi

if [ "$quick" = 0 ]; then
  step "validate f64" 150 rc "$rs" validate "$psi" --backend gpu --precision f64 --samples 3
fi

{
  echo
  echo "## Summary"
  echo
  echo "adapter: ${adapter:-none}; total $(($(date +%s) - start)) s of a $budget s budget; $([ $failed = 0 ] && echo 'every step passed' || echo 'FAILED')"
  echo
  echo "| step | exit code | wall [s] | result |"
  echo "|---|---|---|---|"
  printf '%s\n' "${summary[@]}"
} >>"$report"
echo "gpu-check: report in $report ($([ $failed = 0 ] && echo 'every step passed' || echo 'some step FAILED'))" >&2
exit "$failed"
