#!/usr/bin/env bash
# Performance figures for docs/PERFORMANCE.md. Run on an otherwise idle machine:
#   bash scripts/bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --target hopstab slip_bench sweep_bench >/dev/null
B=build
echo "== single-thread micro-benchmarks (Google Benchmark, median of 5 repetitions)"
$B/bench/slip_bench --benchmark_filter='median|.' 2>/dev/null | grep -E "median|^BM_.*[0-9] us" | grep median || true
echo "== 200 x 200 passive SLIP map sweep (jobs/bench_slip_sweep.ini), rtol = atol = 1e-8"
/usr/bin/python3 scripts/bench_sweep.py --rounds 15
echo "== the same at rtol = atol = 1e-10 (maps twice as expensive)"
/usr/bin/python3 scripts/bench_sweep.py --rounds 7 --set integrator.rtol=1e-10 --set integrator.atol=1e-10
