#!/usr/bin/env bash
# fuzz_test.sh BUILD_DIR: builds the libFuzzer harnesses (tests/fuzz, clang + ASan + UBSan) in
# BUILD_DIR/fuzz and runs each for a short time (HOPSTAB_FUZZ_SECONDS, default 20) from a seed
# corpus made here: result files written by BUILD_DIR/apps/hopstab (sealed, and unsealed as
# hopstab wrote them before seals), the regression inputs in tests/fuzz/regressions, and the
# repository's job files and configs. Fails if a harness reports a crash, a hang (-timeout), an
# out-of-memory (-rss_limit_mb) or a sanitizer error in the process itself. A crash that HDF5
# has inside the reader's child process (io/result_read.cpp) is contained by design and only
# counted. How to run for longer: docs/RELIABILITY.md, "Fuzzing".
# Exit: 0 pass, 1 fail, 77 skipped (no clang or no libFuzzer runtime; the reason is printed).
set -euo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
build=$(cd "${1:-$src/build}" && pwd -P)
secs=${HOPSTAB_FUZZ_SECONDS:-20}
out=$build/fuzz
hopstab=$build/apps/hopstab

command -v clang++ >/dev/null || { echo "SKIPPED: clang++ not installed (scripts/setup.sh installs it)"; exit 77; }
echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' >"${TMPDIR:-/tmp}/hopstab-fuzz-probe.$$.cpp"
if ! clang++ -fsanitize=fuzzer "${TMPDIR:-/tmp}/hopstab-fuzz-probe.$$.cpp" -o "${TMPDIR:-/tmp}/hopstab-fuzz-probe.$$" 2>/dev/null; then
  rm -f "${TMPDIR:-/tmp}/hopstab-fuzz-probe.$$"*
  echo "SKIPPED: clang cannot link -fsanitize=fuzzer (libclang-rt-14-dev missing?)"
  exit 77
fi
rm -f "${TMPDIR:-/tmp}/hopstab-fuzz-probe.$$"*
[[ -x $hopstab ]] || { echo "FAIL: $hopstab not built"; exit 1; }

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S "$src/tests/fuzz" -B "$out" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" >/dev/null
cmake --build "$out" -j"$(nproc 2>/dev/null || echo 2)" >/dev/null

tmp=$(mktemp -d "${TMPDIR:-/tmp}/hopstab-fuzz-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/result" "$tmp/job" "$tmp/artifacts"
cat >"$tmp/map.ini" <<'INI'
[job]
name = fuzz_seed
analysis = map
[model]
name = slip
mass = 80
l0 = 1
g = 9.81
gamma = 20
theta_td = 110 deg
[grid]
model.theta_td = linspace(100, 120, 3) deg
analysis.xdot = 1, 2, 3
[analysis]
y = 1.2
INI
"$hopstab" run "$tmp/map.ini" --quiet --output "$tmp/result/map.h5"
"$hopstab" run "$tmp/map.ini" --quiet --shard 1/2 --output "$tmp/result/shard.h5"
# Unsealed copies (the format before seals): the user block dropped, the version-0 superblock's
# base address (bytes 24-31) set to 0 and its end-of-file address (bytes 40-47) to the new size.
for f in map shard; do
  /usr/bin/python3 - "$tmp/result/$f.h5" "$tmp/result/${f}_unsealed.h5" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read()[512:])
b[24:32] = struct.pack("<Q", 0)
b[40:48] = struct.pack("<Q", len(b))
open(sys.argv[2], "wb").write(b)
PY
done
cp "$src"/tests/fuzz/regressions/* "$tmp/result/"
cp "$src"/jobs/smoke/*.ini "$src"/configs/*.ini "$tmp/job/"

status=0
for h in result_file job_file; do
  corpus=$tmp/result
  [[ $h == job_file ]] && corpus=$tmp/job
  log=$tmp/$h.log
  set +e
  (cd "$tmp" && TMPDIR=$tmp "$out/${h}_fuzz" -max_total_time="$secs" -timeout=60 -rss_limit_mb=2048 \
    -artifact_prefix="$tmp/artifacts/" -print_final_stats=1 "$corpus" >"$log" 2>&1)
  rc=$?
  set -e
  runs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
  contained=$(grep -c '^==[0-9]*==ERROR' "$log" || true)
  echo "$h: exit $rc, ${runs:-?} inputs in $secs s, contained child reports: $contained"
  if [[ $rc -ne 0 ]]; then
    echo "FAIL: ${h}_fuzz stopped (exit $rc); last lines:"
    tail -30 "$log"
    status=1
  fi
done
exit $status
