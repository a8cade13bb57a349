#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The GPy side-by-side of docs/learning.md: `pirouette train --bench` with its
# defaults (no per-matrix flags) on the four shared CMU matrices, one core,
# against GPy's figures in tests/data/learn/gpy_reference.json (same split:
# rows i % 10 == 0 held out; same RMSE definitions). Prints a Markdown table.
# usage: toolchain/gpy_compare.sh [path/to/pirouette] [extra bench flags...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/build/host-release/firmware/pirouette}
shift || true
ref=$root/tests/data/learn/gpy_reference.json
commit=$(git -C "$root" rev-parse --short HEAD)
dirty=$(git -C "$root" status --porcelain --untracked-files=no | grep -q . && echo "+dirty" || true)
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "commit \`$commit$dirty\`, $(nproc)-core $cpu, $(uname -sr), load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "flags: \`--bench FILE${*:+ $*}\` (defaults), OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1"
echo
echo "| matrix | GPy CPU s | ours CPU s | CPU ratio | GPy LS latent | ours LS latent | GPy back-mapped | ours back-mapped | ours stop | goal met |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---|---|"
for m in cmu_01_01_30fps cmu_05_02_30fps cmu_13_29_30fps_900 cmu_07_05_60fps; do
	out=$(OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 nice "$bin" train --bench "$root/tests/data/learn/$m.csv" "$@" |
		grep -v '^  iteration')
	ours_cpu=$(sed -n 's/.*(training \([0-9.]*\) s, fit \([0-9.]*\) s).*/\1 \2/p' <<<"$out" | awk '{print $1 + $2}')
	ours_bm=$(sed -n 's/.*back-mapping \([0-9.]*\),.*/\1/p' <<<"$out")
	ours_ls=$(sed -n 's/.*least-squares latent \([0-9.]*\),.*/\1/p' <<<"$out")
	stop=$(sed -n 's/.*stop: \(.*\), final |gradient|_inf \([^,]*\),.*/\1 (|g|_inf \2)/p' <<<"$out")
	read -r g_cpu g_ls g_bm < <(jq -r ".matrices.\"$m\".gpy | \"\(.cpu_s_optimize) \(.rmse_deg_ls_latent) \(.rmse_deg_back_mapped)\"" "$ref")
	awk -v m="$m" -v gc="$g_cpu" -v oc="$ours_cpu" -v gl="$g_ls" -v ol="$ours_ls" -v gb="$g_bm" -v ob="$ours_bm" -v st="$stop" 'BEGIN {
		ok = (oc <= gc / 20 ? "CPU yes" : "CPU no") ", " (ol <= gl ? "LS yes" : "LS no") ", " (ob <= gb ? "BM yes" : "BM no");
		printf "| `%s` | %.1f | %.2f | %.0fx | %.3f | %.3f | %.3f | %.3f | %s | %s |\n", m, gc, oc, gc / oc, gl, ol, gb, ob, st, ok }'
done
echo
echo "CPU: ours = training + held-out latent fits (process CPU time, \`--bench\` output); GPy = m.optimize only."
