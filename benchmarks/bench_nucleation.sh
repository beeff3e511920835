#!/usr/bin/env bash
# Nucleation of new cuts (issue 15 part 4, --nucleate): the same runs with and without it, from
# the default normals:8 and from one small cap (a 2-region patch: init), measured from the output
# files like a user would (uvcheck.py on cut_mesh.obj: charts, mean |log area|, seam/sqrt(area)).
# Prints one JSON row per run (JSON lines; benchmarks/nucleation.json holds the measured rows).
#
# usage: benchmarks/bench_nucleation.sh [--cli PATH] [--out FILE] [--tries N]
#   --cli PATH  the cutflow executable (default build/cutflow, relative to the repository root)
#   --out FILE  output (default: stdout)
#   --tries N   the --nucleate value of the "on" runs (default 8)
# Needs python3 (uvcheck.py, ../shared/tools); by hand only, not from the tests.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
cli="build/cutflow"
out="/dev/stdout"
tries=8
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cli) cli="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --tries) tries="$2"; shift 2 ;;
    *) echo "bench_nucleation.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x "$cli" ]] || { echo "bench_nucleation.sh: $cli is not executable (build cutflow_cli)" >&2; exit 1; }
uvcheck="../shared/tools/uvcheck.py"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
[[ "$out" == /dev/stdout ]] || : > "$out"
# mesh | a small cap on it (patch:X,Y,Z,R at one of its vertices) | extra flags ("" = the defaults:
# Hencky, distortion target 0.1)
runs=(
  "examples/data/spot.obj|patch:0.348799,-0.334989,-0.0832331,0.1|"
  "../shared/meshes/hand.off|patch:0.30201,0.170357,-0.136645,0.05|"
  "examples/data/spot.obj|patch:0.348799,-0.334989,-0.0832331,0.1|--energy hencky --length 0.01 --iters 300"
)
for run in "${runs[@]}"; do
  IFS='|' read -r mesh cap extra <<< "$run"
  for init in normals:8 "$cap"; do
    for n in 0 "$tries"; do
      dir="$tmp/run"
      rm -rf "$dir"
      start=$(date +%s.%N)
      # shellcheck disable=SC2086
      "$cli" flow "$mesh" -o "$dir" --init "$init" --nucleate "$n" --quiet $extra
      end=$(date +%s.%N)
      python3 - "$dir" "$mesh" "$init" "$n" "$extra" "$start" "$end" "$uvcheck" >> "$out" <<'PY'
import json, subprocess, sys
d, mesh, init, n, extra, start, end, uvcheck = sys.argv[1:9]
r = json.load(open(d + "/report.json"))
uv = json.loads(subprocess.run(["python3", uvcheck, d + "/cut_mesh.obj"], capture_output=True,
                               text=True, check=True).stdout)
it, fin = r["iterations"], r["final"]
sqrt_area = fin["cut_length"] / fin["cut_length_over_sqrt_area"]
print(json.dumps({
    "mesh": mesh, "init": init, "nucleate": int(n), "flags": extra or "(defaults)",
    "status": r["status"], "charts": uv["charts"],
    "mean_abs_log_area": round(uv["mean_abs_log_area"], 4),
    "seam_over_sqrt_area": round(uv["seam_length"] / sqrt_area, 3),
    "regions": fin["regions"], "nucleated_records": sum(1 for x in it if x.get("nucleated")),
    "records": len(it), "E_total_written": fin["E_total"],
    "final_alpha": r.get("distortion_target", {}).get("final_alpha"),
    "seconds": round(float(end) - float(start), 1)}))
PY
    done
  done
done
[[ "$out" == /dev/stdout ]] || echo "wrote $out" >&2
