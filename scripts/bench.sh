#!/usr/bin/env bash
# Runs the Google Benchmark suite (bin/cullkit_bench) from one command and writes JSON.
#   bash scripts/bench.sh [OUT.json] [extra Google Benchmark flags...]
# Builds build/release (Release) first unless CULLKIT_BENCH_BUILD_DIR points at a built tree.
# Defaults: OUT = bench-results.json, 5 repetitions per benchmark, medians reported
# (--benchmark_report_aggregates_only), console table on stdout as it runs.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-results.json}
if [[ $# -gt 0 ]]; then shift; fi
dir=${CULLKIT_BENCH_BUILD_DIR:-build/release}
if [[ -z "${CULLKIT_BENCH_BUILD_DIR:-}" ]]; then
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCULLKIT_BUILD_BENCH=ON >/dev/null
  cmake --build "$dir" -j "$(nproc)" --target cullkit_bench
fi
bin="$dir/bin/cullkit_bench"
if [[ ! -x "$bin" ]]; then
  echo "error: $bin not found (no bench/*.cpp, or the build failed)" >&2
  exit 1
fi
"$bin" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out" --benchmark_out_format=json "$@"
echo "wrote $out" >&2
