#!/usr/bin/env bash
# Performance figures for docs/PERFORMANCE.md. Run on an otherwise idle machine:
#   bash scripts/bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --target hopstab slip_bench sweep_bench >/dev/null
B=build
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "== single-thread micro-benchmarks (Google Benchmark, median of 5 repetitions)"
$B/bench/slip_bench --benchmark_filter='median|.' 2>/dev/null | grep -E "median|^BM_.*[0-9] us" | grep median || true
echo "== 200 x 200 passive SLIP map sweep (jobs/bench_slip_sweep.ini)"
for t in 1 2; do
  /usr/bin/time -f "write-once process threads $t wall_s %e maxrss_kb %M" \
    $B/bench/sweep_bench jobs/bench_slip_sweep.ini $t "$tmp/once$t.h5"
  /usr/bin/time -f "hopstab run threads $t wall_s %e maxrss_kb %M" \
    $B/apps/hopstab run jobs/bench_slip_sweep.ini --threads $t --quiet --output "$tmp/run$t.h5" >/dev/null
done
echo "== the same at rtol = atol = 1e-10 (maps twice as expensive)"
for t in 1 2; do
  /usr/bin/time -f "write-once process threads $t wall_s %e" \
    $B/bench/sweep_bench jobs/bench_slip_sweep.ini $t "$tmp/once$t.h5" integrator.rtol=1e-10 integrator.atol=1e-10
  /usr/bin/time -f "hopstab run threads $t wall_s %e" $B/apps/hopstab run jobs/bench_slip_sweep.ini \
    --threads $t --quiet --output "$tmp/run10_$t.h5" --set integrator.rtol=1e-10 --set integrator.atol=1e-10 >/dev/null
done
echo "== peak memory vs grid size (2 threads)"
for n in 50 100 200 400; do
  /usr/bin/time -f "grid ${n}x${n} maxrss_kb %M wall_s %e" \
    $B/apps/hopstab run jobs/bench_slip_sweep.ini --threads 2 --quiet --output "$tmp/mem$n.h5" \
    --set "grid.model.theta_td=linspace(100, 125, $n) deg" --set "grid.analysis.xdot=linspace(1, 6, $n)" >/dev/null
done
