#!/usr/bin/env bash
# Runs the cut-flow benchmark suite and writes one JSON file.
#
# usage: benchmarks/run_benchmarks.sh [--bench PATH] [--iters N] [--large] [--out FILE]
#   --bench PATH  the bench_flow executable (default: build/bench_flow, relative to the
#                 repository root)
#   --iters N     flow steps per run (default 10)
#   --large       also run 100 iterations (default line search, 1 BLAS thread) on a ~1.1M-face
#                 mesh, bunny_watertight midpoint-subdivided twice (about 10 minutes)
#   --out FILE    output (default benchmarks/results.json)
# Run from anywhere: it changes to the repository root so that ../shared/meshes resolves.
# Every configuration runs in its own process, so each peak_rss_mb belongs to one run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bench="build/bench_flow"
iters=10
large=0
out="benchmarks/results.json"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bench) bench="$2"; shift 2 ;;
    --iters) iters="$2"; shift 2 ;;
    --large) large=1; shift ;;
    --out) out="$2"; shift 2 ;;
    *) echo "run_benchmarks.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x "$bench" ]] || { echo "run_benchmarks.sh: $bench is not executable (build bench_flow)" >&2; exit 1; }

# Every row runs the default mode (line search) first, then the adaptive step, from the same
# initial cut: bench_flow reports factorization-equivalents per iteration (wall and CPU) and the
# time to quality of each. The issue-15 target rows first: >= 50k vertices with 10 regions.
runs=()
for m in kitten.obj; do
  for e in dirichlet hencky; do
    echo "10-region (normals:10, $e): $m" >&2
    runs+=("$("$bench" --iters "$iters" --multi normals:10 --energy "$e" "../shared/meshes/$m")")
  done
done
# The authors' reference configuration (issue 8): spot subdivided to 47k vertices, Hencky, 10
# regions.
echo "10-region Hencky: spot subdivided to 47k vertices" >&2
runs+=("$("$bench" --iters "$iters" --multi normals:10 --energy hencky --subdivide-to 90000 \
  ../shared/meshes/spot.obj)")
echo "10-region (normals:10): bunny_watertight.obj" >&2
runs+=("$("$bench" --iters "$iters" --multi normals:10 ../shared/meshes/bunny_watertight.obj)")
meshes=(spot.obj bunny_watertight.obj armadillo.obj kitten.obj)
for m in "${meshes[@]}"; do
  echo "two-region: $m" >&2
  runs+=("$("$bench" --iters "$iters" "../shared/meshes/$m")")
done
# An open mesh: the extension frees the boundary, so two numeric factorizations per iteration.
echo "two-region (open mesh): face_bff.obj" >&2
runs+=("$("$bench" --iters "$iters" ../shared/meshes/face_bff.obj)")
if [[ $large -eq 1 ]]; then
  echo "two-region: bunny_watertight subdivided to >= 1M faces, 100 iterations" >&2
  runs+=("$("$bench" --iters 100 --step line-search --subdivide-to 1000000 \
    ../shared/meshes/bunny_watertight.obj)")
fi

commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
dirty=false
[[ -n "$(git status --porcelain 2>/dev/null)" ]] && dirty=true
{
  printf '{"generated":"%s","host":"%s","cores":%s,"commit":"%s","dirty_tree":%s,"iterations":%s,"runs":[\n' \
    "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$(uname -n)" "$(nproc)" "$commit" "$dirty" "$iters"
  for i in "${!runs[@]}"; do
    [[ $i -gt 0 ]] && printf ',\n'
    printf '%s' "${runs[$i]}"
  done
  printf '\n]}\n'
} > "$out"
echo "wrote $out" >&2
