#!/usr/bin/env bash
# slurm_test.sh BUILD_DIR: the SLURM array launcher (scripts/cluster/submit) end to end against a
# real single-node Slurm started on this machine (scripts/cluster/local-slurm).
#
#  1. installs slurm-wlm + munge if missing (needs root; otherwise prints SKIPPED and exits 77)
#  2. starts munge + slurmctld + slurmd in a temporary state dir; a trap stops them, by pid, always
#  3. runs the test sweep (tests/cluster/slurm_test.ini) on one machine (hopstab run) as the reference
#  4. submits it as 3 array tasks + a dependent merge; waits; compares the merged file with the
#     reference, dataset by dataset (scripts/h5compare.py)
#  5. submits again into a fresh results dir, scancels array task 2 while it runs, runs submit
#     again (it must resubmit shard 2, resumed, and only unfinished shards), waits, compares again;
#     a third submit must find nothing to do
#
# Environment (all optional): HOPSTAB_SLURM_TEST_JOB (job file; default tests/cluster/slurm_test.ini),
# HOPSTAB_SLURM_TEST_BUDGET (seconds for the whole test; default 270), HOPSTAB_H5COMPARE (compare
# command; default /usr/bin/python3 scripts/h5compare.py), KEEP_TMP=1 (keep the temp dir).
# Exit: 0 pass, 1 fail, 77 skipped (with the reason on stdout).
set -euo pipefail

t0=$SECONDS
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
build=${1:-$src/build}
# The sweep: tests/cluster/slurm_test.ini, a passive SLIP stability map sized so that a shard runs
# for a few seconds (jobs/smoke/slip_map.ini finishes a shard in well under a second, too fast to
# scancel a task mid-run).
job=${HOPSTAB_SLURM_TEST_JOB:-$src/tests/cluster/slurm_test.ini}
budget=${HOPSTAB_SLURM_TEST_BUDGET:-270}
if [[ -n ${HOPSTAB_H5COMPARE:-} ]]; then
  read -r -a compare <<<"$HOPSTAB_H5COMPARE"
else
  compare=(/usr/bin/python3 "$src/scripts/h5compare.py")
fi
cluster=$src/scripts/cluster

step() { echo "[slurm_test $((SECONDS - t0)) s] $*"; }
skip() {
  echo "SKIPPED: $*"
  exit 77
}
failed=0
fail() {
  failed=1
  echo "FAIL: $*"
  exit 1
}
left() { echo $((budget - (SECONDS - t0))); }

# --- prerequisites -------------------------------------------------------------------------------
[[ -d $build ]] || fail "build dir '$build' not found (usage: slurm_test.sh BUILD_DIR)"
build=$(cd "$build" && pwd -P)
hopstab=$build/apps/hopstab
[[ -x $hopstab ]] || fail "$hopstab not built"
usage=$("$hopstab" run --help 2>&1 || true)
[[ $usage == *--shard* ]] || fail "$hopstab run has no --shard option"
[[ -f $job ]] || fail "test job $job not found"

[[ $(id -u) -eq 0 ]] ||
  skip "not root: the test installs slurm-wlm/munge if missing and runs slurmctld/slurmd as SlurmUser=root"
export PATH=$PATH:/usr/sbin:/sbin
missing=()
for b in sbatch squeue scancel scontrol sinfo slurmctld slurmd munged; do
  command -v "$b" >/dev/null || missing+=("$b")
done
if ((${#missing[@]})); then
  command -v apt-get >/dev/null || skip "Slurm not installed (${missing[*]} missing) and no apt-get"
  step "installing slurm-wlm munge (missing: ${missing[*]})"
  export DEBIAN_FRONTEND=noninteractive
  if ! apt-get install -y --no-install-recommends slurm-wlm munge >/tmp/slurm_test_apt.log 2>&1; then
    { apt-get update && apt-get install -y --no-install-recommends slurm-wlm munge; } \
      >>/tmp/slurm_test_apt.log 2>&1 ||
      skip "apt-get install slurm-wlm munge failed (offline?); see /tmp/slurm_test_apt.log"
  fi
  step "installed"
fi

# --- local cluster, always stopped ---------------------------------------------------------------
tmp=$(mktemp -d "${TMPDIR:-/tmp}/hopstab-slurm-test.XXXXXX")
state=$tmp/slurm
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  "$cluster/local-slurm" stop "$state" || true
  if ((rc != 0 || failed)); then
    if [[ -d $state/log ]]; then
      echo "--- slurmctld.log (tail)"
      tail -n 30 "$state/log/slurmctld.log" 2>/dev/null || true
      echo "--- slurmd.log (tail)"
      tail -n 30 "$state/log/slurmd.log" 2>/dev/null || true
    fi
    for f in "$tmp"/r*/logs/*.log; do
      [[ -f $f ]] || continue
      echo "--- $f (tail)"
      tail -n 15 "$f"
    done
    echo "temp dir kept: $tmp"
  elif [[ ${KEEP_TMP:-0} == 1 ]]; then
    echo "temp dir kept: $tmp"
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

step "starting local Slurm in $state"
"$cluster/local-slurm" start "$state" --timeout 60 >/dev/null || fail "local-slurm start failed"
export SLURM_CONF=$state/slurm.conf

# State of a job (JOBID or ARRAYJOB_TASK) while slurmctld remembers it (MinJobAge=600).
job_state() {
  scontrol show job -o "$1" 2>/dev/null | grep -oE 'JobState=[A-Z_]+' | head -1 | cut -d= -f2
}
terminal() { [[ -n $1 && ! $1 =~ ^(PENDING|RUNNING|CONFIGURING|COMPLETING|REQUEUED|RESIZING|SUSPENDED)$ ]]; }
# Wait until the job ends, within the test's budget; its final state goes to $st.
wait_job() {
  local id=$1
  while :; do
    st=$(job_state "$id")
    terminal "$st" && break
    (($(left) > 0)) || fail "job $id still '${st}' when the ${budget}s budget ran out"
    sleep 0.5
  done
}
# A count from `hopstab status F` ("points: 10 ok, 0 failed, 3 pending"): KEY is ok|pending;
# empty when the file cannot be read.
count() {
  "$hopstab" status "$2" 2>/dev/null | grep -ioE "[0-9]+ $1|$1[:= ]+[0-9]+" | head -1 | grep -oE '[0-9]+' || true
}
field() { awk -v k="$1" '$1 == k { print $2; exit }' <<<"$2"; }

name=$(awk '
  /^[ \t]*\[/ { sec = $0; gsub(/[ \t\[\]]/, "", sec); next }
  sec == "job" && /^[ \t]*name[ \t]*=/ {
    v = $0; sub(/^[^=]*=/, "", v); sub(/[;#].*$/, "", v); gsub(/^[ \t]+|[ \t]+$/, "", v)
    print v; exit }' "$job")
[[ -n $name ]] || name=$(basename "$job" .ini)

submit=("$cluster/submit" "$job" 3 --hopstab "$hopstab" --time 5)

# --- reference: one machine ----------------------------------------------------------------------
step "reference run on one machine"
ts=$SECONDS
"$hopstab" run "$job" --output "$tmp/single.h5" >"$tmp/single.log" 2>&1 ||
  fail "single-machine hopstab run failed: $(tail -n 5 "$tmp/single.log")"
step "reference done in $((SECONDS - ts)) s"

# --- 1: three array tasks + merge ----------------------------------------------------------------
step "submit 3 shards + merge into $tmp/r1"
ts=$SECONDS
out=$("${submit[@]}" --results "$tmp/r1") || fail "submit failed"
echo "$out"
aj=$(field array "$out")
mj=$(field merge "$out")
[[ -n $aj && -n $mj ]] || fail "submit printed no job ids"
[[ $(awk '$1 == "array" { print $3 }' <<<"$out") == 1-3 ]] || fail "first submit must run shards 1-3"
wait_job "$mj"
[[ $st == COMPLETED ]] || fail "merge job $mj ended $st"
for i in 1 2 3; do
  st=$(job_state "${aj}_$i")
  [[ $st == COMPLETED ]] || fail "array task ${aj}_$i ended $st"
  [[ -s $tmp/r1/logs/$name.shard$i-of-3.job$aj.log ]] || fail "no log for shard $i"
done
[[ -f $tmp/r1/$name.h5 ]] || fail "merged file $tmp/r1/$name.h5 missing"
step "array + merge done in $((SECONDS - ts)) s; comparing with the reference"
"${compare[@]}" "$tmp/single.h5" "$tmp/r1/$name.h5" || fail "merged file differs from the single run"

# --- 2: cancel one array task mid-run, resubmit --------------------------------------------------
step "submit into $tmp/r2, then scancel task 2 mid-run"
ts=$SECONDS
out=$("${submit[@]}" --results "$tmp/r2") || fail "submit failed"
echo "$out"
aj=$(field array "$out")
mj=$(field merge "$out")
shard2=$tmp/r2/$name.shard2-of-3.h5
# Cancel once task 2 runs and has finished at least one point (or after 2 s of running when its
# file cannot be read while written).
run_since=""
while :; do
  st=$(job_state "${aj}_2")
  terminal "$st" && fail "task ${aj}_2 ended ($st) before it could be cancelled: the test job is too small for this test"
  if [[ $st == RUNNING ]]; then
    [[ -n $run_since ]] || run_since=$SECONDS
    d=$(count ok "$shard2")
    [[ -n $d && $d -gt 0 ]] && break
    ((SECONDS - run_since >= 2)) && break
  fi
  (($(left) > 0)) || fail "task ${aj}_2 never ran"
  sleep 0.1
done
scancel "${aj}_2"
wait_job "${aj}_2"
[[ $st == CANCELLED ]] || fail "task ${aj}_2 ended $st after scancel"
p=$(count pending "$shard2")
d=$(count ok "$shard2")
step "task 2 cancelled: shard 2 has ok=${d:-?} pending=${p:-?}"
[[ -n $p && $p -gt 0 ]] || fail "shard 2 was complete before the cancel took effect; nothing to resume"
before=()
for i in 1 3; do
  if [[ $(count pending "$tmp/r2/$name.shard$i-of-3.h5") == 0 ]]; then before+=("$i"); fi
done

step "submit again (complete before: ${before[*]:-none})"
out=$("${submit[@]}" --results "$tmp/r2") || fail "resubmit failed"
echo "$out"
# The array list (sbatch --array syntax, e.g. 1-2,5) as ",1,2,5,".
list=,
for r in $(awk '$1 == "array" { print $3 }' <<<"$out" | tr , ' '); do
  for ((i = ${r%-*}; i <= ${r#*-}; i++)); do list+=$i,; done
done
mj2=$(field merge "$out")
[[ -n $mj2 ]] || fail "resubmit printed no merge job"
[[ $list == *,2,* ]] || fail "resubmit did not resubmit the cancelled shard 2 (array list '$list')"
for i in "${before[@]}"; do
  if [[ $list == *,$i,* ]]; then fail "resubmit resubmitted shard $i, which was complete"; fi
done
st=$(job_state "$mj")
[[ $st == CANCELLED ]] || fail "the first merge job $mj was not cancelled (state $st)"
# Submitting again while that runs must not submit anything new: it reports the waiting merge.
out3=$("${submit[@]}" --results "$tmp/r2") || fail "submit while the resubmitted shard runs failed"
[[ $out3 == "merge $mj2" || $out3 == complete ]] ||
  fail "submit while the resubmitted shard runs should report merge $mj2, printed: $out3"
wait_job "$mj2"
[[ $st == COMPLETED ]] || fail "merge job $mj2 ended $st"
[[ -f $tmp/r2/$name.h5 ]] || fail "merged file $tmp/r2/$name.h5 missing"
# The resubmitted task resumed shard 2: it computed only the points that were pending.
aj2=$(field array "$out")
log2=$tmp/r2/logs/$name.shard2-of-3.job$aj2.log
c=$(grep -oE '[0-9]+ computed now' "$log2" | grep -oE '[0-9]+' | tail -1 || true)
[[ -n $c ]] || fail "no 'N computed now' line in $log2"
((c > 0 && c <= p)) || fail "resumed shard 2 computed $c points; $p were pending"
step "resumed shard 2 computed $c points (pending after the cancel: $p)"
step "resumed array + merge done in $((SECONDS - ts)) s; comparing with the reference"
"${compare[@]}" "$tmp/single.h5" "$tmp/r2/$name.h5" || fail "merged file after cancel+resubmit differs from the single run"

out=$("${submit[@]}" --results "$tmp/r2") || fail "third submit failed"
[[ $out == complete ]] || fail "third submit should find nothing to do, printed: $out"

step "PASSED in $((SECONDS - t0)) s"
