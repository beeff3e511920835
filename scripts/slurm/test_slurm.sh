#!/usr/bin/env bash
# The `slurm` test (CTest): starts a one-node Slurm (local_slurm.sh), submits a batch over a
# handful of shared meshes and one garbage file as a 2-task array plus an afterany merge
# (submit.sh), waits, and checks the merged summary against a local `-j 2` run: same statuses;
# per mesh cut.obj, cut_mesh.obj, fields.ply and pattern.svg byte-identical, report.json equal
# but for timings and paths. Stops every daemon it started, also on failure.
#   test_slurm.sh CUTFLOW_BINARY MESH_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cli=${1:?usage: test_slurm.sh CUTFLOW_BINARY MESH_DIR}
meshes=${2:?usage: test_slurm.sh CUTFLOW_BINARY MESH_DIR}
if [ "$(id -u)" -ne 0 ]; then
  echo "test_slurm: skipped: needs root to start slurmd" >&2
  exit 77
fi
if [ ! -d /sys/devices/system/cpu ]; then
  # slurmd reads the CPU topology from sysfs (hwloc); a bare chroot has no /sys.
  echo "test_slurm: skipped: /sys is not mounted, slurmd cannot read the CPU topology" >&2
  exit 77
fi
work=$(mktemp -d /tmp/cutflow_slurm_test.XXXXXX)
chmod 0755 "$work"  # munged runs as munge and keeps its socket and log below
cleanup() {
  local rc=$?
  bash "$here/local_slurm.sh" stop "$work/slurm" || true
  if [ $rc -eq 0 ]; then rm -rf "$work"; else echo "test_slurm: FAILED; files kept in $work" >&2; fi
}
trap cleanup EXIT
fail() { echo "test_slurm: $*" >&2; exit 1; }

slurm_env=$(bash "$here/local_slurm.sh" start "$work/slurm") || fail "Slurm did not start"
eval "$slurm_env"
mkdir -p "$work/in"
for m in spot.obj bob_torus.ply hand.off decimated_knight.off sphere966.off hourglass_ico.obj; do
  cp "$meshes/$m" "$work/in/" || fail "missing shared mesh $meshes/$m"
done
echo "not a mesh" > "$work/in/garbage.obj"
opts=(--iters 3 --quiet)

export CUTFLOW="$cli"
cd "$work"
read -r array merge < <(bash "$here/submit.sh" 2 "$work/cluster" "$work/in" "${opts[@]}")
echo "test_slurm: array job $array, merge job $merge"
"$cli" batch "$work/in" -o "$work/local" -j 2 "${opts[@]}" || [ $? -eq 1 ] || fail "local batch failed"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && [ -f "$work/cluster/merged/summary.jsonl" ] ||
  { cat "$work"/cluster/slurm-*.log >&2 || true; fail "the jobs did not finish in 300 s"; }

# Same inputs with the same statuses (lines sorted by input).
pairs() { sed -E 's/^\{"input":"([^"]*)","output":"[^"]*","status":"([a-z]*)".*/\1 \2/' "$1" | sort; }
diff <(pairs "$work/local/summary.jsonl") <(pairs "$work/cluster/merged/summary.jsonl") ||
  fail "statuses differ between the local run and the Slurm run"
[ "$(wc -l < "$work/local/summary.jsonl")" -eq 7 ] || fail "expected 7 summary lines"
grep -q '"input":"[^"]*garbage.obj","output":"[^"]*","status":"refused"' "$work/cluster/merged/summary.jsonl" ||
  fail "garbage.obj is not refused"

# Per mesh: the outputs are byte-identical; report.json differs only in timings and paths.
strip() {
  tr -d '\n' < "$1" |
    sed -E 's/"stages": *\{[^}]*\}//g; s/"[a-z_]*seconds": *[^,}]*//g; s/"path": *"[^"]*"//g' 
}
for m in spot.obj bob_torus.ply hand.off decimated_knight.off sphere966.off hourglass_ico.obj; do
  found=("$work"/cluster/shard-*/"$m")
  [ -d "${found[0]}" ] || fail "no Slurm output for $m"
  for f in cut.obj cut_mesh.obj fields.ply pattern.svg; do
    [ -f "$work/local/$m/$f" ] || continue  # e.g. no pattern for a failed flattening
    cmp -s "$work/local/$m/$f" "${found[0]}/$f" || fail "$m/$f differs"
  done
  cmp -s <(strip "$work/local/$m/report.json") <(strip "${found[0]}/report.json") ||
    fail "$m/report.json differs beyond timings and paths"
done
echo "test_slurm: ok ($(wc -l < "$work/cluster/merged/summary.jsonl") inputs over 2 array tasks, merged)"
