#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Draws docs/img/core_scaling.png from core_bench's JSON output:
#   build/bin/core_bench --benchmark_filter=BM_PlanScaling \
#     --benchmark_out=core_bench.json --benchmark_out_format=json
#   docs/img/plot_core_bench.sh core_bench.json [out.png]
# Needs jq and gnuplot (gnuplot-nox).
set -euo pipefail
json=${1:?usage: plot_core_bench.sh core_bench.json [out.png]}
out=${2:-$(dirname "$0")/core_scaling.png}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# One "candidates actions plan_cpu_ms" row per scaling run, no duplicates.
jq -r '.benchmarks[] | select(.name | startswith("BM_PlanScaling/")) | select(.run_type == "iteration")
       | "\(.candidates) \(.actions) \(.plan_cpu_ms)"' "$json" | sort -n -k1,1 -k2,2 -u >"$tmp/all"
for a in 20 200; do awk -v a="$a" '$2 == a' "$tmp/all" >"$tmp/actions$a"; done
for c in 5 64; do awk -v c="$c" '$1 == c' "$tmp/all" | sort -n -k2,2 >"$tmp/cands$c"; done

gnuplot <<GP
set terminal pngcairo size 1200,480 font "DejaVu Sans,11"
set output "$out"
set multiplot layout 1,2 title "gkplan core planner scaling (cabinet variants, LAO*, one core, median CPU time per plan)"
set logscale xy
set grid
set key top left
set ylabel "planning time [ms]"
set xlabel "candidates"
set xtics (2, 4, 8, 16, 32, 64)
set xrange [1.6:80]
set yrange [1:5000]
plot "$tmp/actions20" using 1:3 with linespoints lw 2 pt 7 title "20 actions", \
     "$tmp/actions200" using 1:3 with linespoints lw 2 pt 5 title "200 actions", \
     250 with lines dt 2 lc rgb "red" title "target: 64 x 200 < 250 ms"
set xlabel "actions"
set xtics (20, 50, 100, 200)
set xrange [16:250]
plot "$tmp/cands5" using 2:3 with linespoints lw 2 pt 7 title "5 candidates", \
     "$tmp/cands64" using 2:3 with linespoints lw 2 pt 5 title "64 candidates", \
     250 with lines dt 2 lc rgb "red" title "target: 64 x 200 < 250 ms"
unset multiplot
GP
echo "wrote $out"
