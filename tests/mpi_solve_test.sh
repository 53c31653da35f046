#!/bin/bash
# `mpirun -np N ivory_solve` against one process (README, "Distributed solve"): on a tiny
# synthetic capture (4 photos, one held out) the distributed runs must write the same
# fit.json and convergence.csv (less its seconds column), bit for bit, whatever N.
# Usage: mpi_solve_test.sh BUILD_DIR MODE, MODE one of
#   gauss_newton  the default optimiser, 2 and 3 processes (3 training photos: 2+1 and 1+1+1)
#   adam          Adam on 2 processes, and with a minibatch on 3
#   paths         --init=grid and the Ceres line search (lbfgs), 2 processes
#   analyses      --standard_errors and --dump_gradient, 2 processes
#   outputs       the comparison images and the report's standard errors, 2 processes
#   resume        3 iterations on 2 processes, resumed to 6 on 3: the straight single run's bits
#   kill          one process killed (SIGKILL) after a checkpoint ends the job with a message;
#                 `ivory_solve --resume` without MPI then completes with the straight run's bits
#   stop          SIGUSR1 to mpirun (forwarded to every process) stops the job at one checkpoint,
#                 exit 130; resumed on 3 processes it ends with the straight run's bits
#   chunks        the photos' pixels in chunks of one tile (--chunk_tiles=1: 4 per photo, 12
#                 items for 3 photos) shared out over 2 and 3 processes: one process's bits
#   bad_input     bad flags and a bad scene: exit 2 on every process, one message; a photo
#                 missing on one process only: that process says so, the first says how many
# Exit 77 (skipped) when mpirun is not installed.
set -euo pipefail
build="$1"
mode="$2"
if ! command -v mpirun > /dev/null; then
  echo "SKIP: mpirun is not installed (scripts/install-deps.sh installs openmpi-bin)"
  exit 77
fi
# OpenMPI refuses to start as root unless told (CI containers run as root).
if [ "$(id -u)" -eq 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
solve="$build/solver/ivory_solve"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
mpi() {
  local n="$1"
  shift
  timeout 60 mpirun --oversubscribe -np "$n" "$@"
}

"$build/data/ivory_synth" --out="$work/capture" --cameras=1 --lights=4 --width=24 --height=18 \
  --spp=4 --tooth_rings=16 --tooth_segments=16 --max_depth=8 > "$work/synth.log" 2>&1 ||
  { cat "$work/synth.log" >&2; fail "ivory_synth"; }
common=(--scene="$work/capture/scene.json" --spp=1 --max_depth=4 --progress=false
  --compare=false --report=false --holdout=light:L03 --hessian_spp=2 --checkpoint_every=1)

# run NAME N ARGS...: ivory_solve on N processes (N = 0: plain, no mpirun) into $work/NAME.
run() {
  local name="$1" n="$2"
  shift 2
  local cmd=("$solve" "${common[@]}" --out="$work/$name" "$@")
  if [ "$n" -gt 0 ]; then cmd=(mpi "$n" "${cmd[@]}"); fi
  local status=0
  "${cmd[@]}" > "$work/$name.log" 2>&1 || status=$?
  [ "$status" -eq 0 ] || { cat "$work/$name.log" >&2; fail "$name: exit $status"; }
}
# same A B: A's and B's fit.json equal, and their convergence.csv but for the seconds.
same() {
  cmp -s "$work/$1/fit.json" "$work/$2/fit.json" || fail "$1/fit.json differs from $2's"
  cut -d, -f1,3- "$work/$1/convergence.csv" > "$work/$1.rows"
  cut -d, -f1,3- "$work/$2/convergence.csv" > "$work/$2.rows"
  cmp -s "$work/$1.rows" "$work/$2.rows" || {
    diff "$work/$1.rows" "$work/$2.rows" | head -5 >&2
    fail "$1/convergence.csv differs from $2's"
  }
  [ "$(wc -l < "$work/$1.rows")" -gt 2 ] || fail "$1/convergence.csv has no iterations"
}

case "$mode" in
  gauss_newton)
    run one 0 --iterations=3
    run two 2 --iterations=3
    run three 3 --iterations=3
    same two one
    same three one
    grep -q "distributed solve: 3 processes" "$work/three.log" || fail "not 3 processes"
    # The variance-free step test renders every point twice more, collectively.
    run free_one 0 --iterations=3 --gn_step_test_variance_free
    run free_two 2 --iterations=3 --gn_step_test_variance_free
    same free_two free_one
    ;;
  adam)
    run one 0 --optimizer=adam --iterations=3
    run two 2 --optimizer=adam --iterations=3
    same two one
    # A minibatch of 2 of the 3 photos: only theirs are rendered, on 2 of the 3 processes.
    run batch_one 0 --optimizer=adam --iterations=3 --minibatch=2
    run batch_three 3 --optimizer=adam --iterations=3 --minibatch=2
    same batch_three batch_one
    ;;
  paths)
    run grid_one 0 --iterations=2 --init=grid --grid_points=200
    run grid_two 2 --iterations=2 --init=grid --grid_points=200
    same grid_two grid_one
    run lbfgs_one 0 --optimizer=lbfgs --iterations=2
    run lbfgs_two 2 --optimizer=lbfgs --iterations=2
    same lbfgs_two lbfgs_one
    ;;
  analyses)
    run se_one 0 --iterations=0 --standard_errors="$work/se_one.json" --jacobian_spp=2
    run se_two 2 --iterations=0 --standard_errors="$work/se_two.json" --jacobian_spp=2
    cmp -s <(grep -v '"seconds"' "$work/se_one.json") <(grep -v '"seconds"' "$work/se_two.json") ||
      fail "--standard_errors differ"
    run dump_one 0 --iterations=0 --dump_gradient="$work/g_one.json" --holdout=
    run dump_two 2 --iterations=0 --dump_gradient="$work/g_two.json" --holdout=
    cmp -s "$work/g_one.json" "$work/g_two.json" || fail "--dump_gradient differs"
    ;;
  outputs)
    # The outputs after a solve: comparison images (rendered distributed) and the report's
    # standard errors.
    out=(--optimizer=adam --iterations=2 --compare=true --compare_spp=2 --report=true
      --report_standard_errors --jacobian_spp=2)
    run full_one 0 "${out[@]}"
    run full_two 2 "${out[@]}"
    same full_two full_one
    for f in "$work"/full_one/compare/*.png; do
      cmp -s "$f" "$work/full_two/compare/$(basename "$f")" || fail "$(basename "$f") differs"
    done
    cmp -s <(grep -v '"seconds"' "$work/full_one/standard_errors.json") \
      <(grep -v '"seconds"' "$work/full_two/standard_errors.json") ||
      fail "the report's standard errors differ"
    ;;
  resume)
    resume=(--average_tail=0 --checkpoint_every=2)
    run straight 0 "${resume[@]}" --iterations=6
    run split 2 "${resume[@]}" --iterations=3
    cmp -s "$work/split/fit.json" "$work/straight/fit.json" && fail "3 iterations fitted as 6"
    run split 3 "${resume[@]}" --iterations=6 --resume
    same split straight
    ;;
  kill)
    slow=(--spp=8 --iterations=20 --average_tail=0)
    run straight 0 "${slow[@]}"
    mpi 2 "$solve" "${common[@]}" "${slow[@]}" --out="$work/killed" > "$work/killed.log" 2>&1 &
    launcher=$!
    # After the first checkpoint: the process of rank 1 (a child of mpirun) is killed.
    for _ in $(seq 600); do
      [ -f "$work/killed/solver_state.json" ] && break
      sleep 0.02
    done
    [ -f "$work/killed/solver_state.json" ] || fail "no checkpoint within 12 s"
    # Rank 1: the ivory_solve whose environment says so (mpirun and timeout have no rank).
    victim=""
    for pid in $(pgrep -f -- "--out=$work/killed" || true); do
      if tr '\0' '\n' < "/proc/$pid/environ" 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then
        victim=$pid
      fi
    done
    [ -n "$victim" ] || fail "no process of rank 1 found"
    kill -KILL "$victim"
    status=0
    wait "$launcher" || status=$?
    [ "$status" -ne 0 ] || fail "the job survived the death of a process"
    [ "$status" -ne 124 ] || fail "the job hung after a process died"
    grep -q "exited on signal 9\|signal 9 (Killed)" "$work/killed.log" ||
      { cat "$work/killed.log" >&2; fail "no message naming the killed process"; }
    grep -q '"stage_iteration"' "$work/killed/solver_state.json" || fail "checkpoint damaged"
    done_iterations="$(grep -o '"stage_iteration": [0-9]*' "$work/killed/solver_state.json" |
      grep -o '[0-9]*$')"
    [ "${done_iterations:-20}" -lt 20 ] || fail "the job finished before the kill"
    run killed 0 "${slow[@]}" --resume
    same killed straight
    ;;
  stop)
    slow=(--spp=8 --iterations=20 --average_tail=0)
    run straight 0 "${slow[@]}"
    mpi 2 "$solve" "${common[@]}" "${slow[@]}" --out="$work/stopped" > "$work/stopped.log" 2>&1 &
    launcher=$!
    for _ in $(seq 600); do
      [ -f "$work/stopped/solver_state.json" ] && break
      sleep 0.02
    done
    [ -f "$work/stopped/solver_state.json" ] || fail "no checkpoint within 12 s"
    for pid in $(pgrep -x 'mpirun|mpiexec|orterun' || true); do
      tr '\0' ' ' < "/proc/$pid/cmdline" | grep -qF -- "--out=$work/stopped" && kill -USR1 "$pid"
    done
    status=0
    wait "$launcher" || status=$?
    [ "$status" -eq 130 ] || { cat "$work/stopped.log" >&2; fail "exit $status, not 130"; }
    grep -q "continue with --resume" "$work/stopped.log" || fail "no word on how to continue"
    stopped_at="$(grep -o '"stage_iteration": [0-9]*' "$work/stopped/solver_state.json" |
      grep -o '[0-9]*$')"
    [ "${stopped_at:-20}" -lt 20 ] || fail "the job finished before the stop request"
    run stopped 3 "${slow[@]}" --resume
    same stopped straight
    ;;
  chunks)
    run one 0 --iterations=3 --chunk_tiles=1
    run two 2 --iterations=3 --chunk_tiles=1
    run three 3 --iterations=3 --chunk_tiles=1
    same two one
    same three one
    ;;
  bad_input)
    # Every process records its own exit status; each case: arguments, then a word the one
    # message must contain.
    sed 's/"albedo"/"albdo"/' "$work/capture/scene.json" > "$work/capture/typo.json"
    cases=("--optimizer=newton" "newton" "--scene=$work/capture/typo.json" "albdo")
    for ((c = 0; c < ${#cases[@]}; c += 2)); do
      args="${cases[c]}" word="${cases[c + 1]}"
      rm -f "$work"/rc.*
      status=0
      timeout 60 mpirun --oversubscribe -np 2 sh -c \
        "\"\$0\" \"\$@\"; s=\$?; echo \$s > $work/rc.\$OMPI_COMM_WORLD_RANK; exit \$s" \
        "$solve" "${common[@]}" --out="$work/bad" "$args" > "$work/bad.log" 2>&1 || status=$?
      [ "$status" -eq 2 ] || { cat "$work/bad.log" >&2; fail "$args: mpirun exit $status"; }
      for rank in 0 1; do
        [ "$(cat "$work/rc.$rank" 2> /dev/null)" = 2 ] || fail "$args: rank $rank did not exit 2"
      done
      [ "$(grep -c "^ivory_solve: " "$work/bad.log")" -eq 1 ] ||
        { cat "$work/bad.log" >&2; fail "$args: not exactly one message"; }
      grep "^ivory_solve: " "$work/bad.log" | grep -qF "$word" ||
        { cat "$work/bad.log" >&2; fail "$args: the message does not name '$word'"; }
    done
    # A photo missing on the machine of process 1 only (its copy of the capture lacks it).
    cp -r "$work/capture" "$work/node1"
    rm "$work/node1/photos/center_L01.exr"
    rm -f "$work"/rc.*
    status=0
    timeout 60 mpirun --oversubscribe -np 2 sh -c \
      "r=\$OMPI_COMM_WORLD_RANK; d=$work/capture; [ \$r = 1 ] && d=$work/node1;
       \"\$0\" \"\$@\" --scene=\$d/scene.json; s=\$?; echo \$s > $work/rc.\$r; exit \$s" \
      "$solve" "${common[@]}" --out="$work/bad" > "$work/bad.log" 2>&1 || status=$?
    [ "$status" -eq 2 ] || { cat "$work/bad.log" >&2; fail "one missing photo: mpirun exit $status"; }
    for rank in 0 1; do
      [ "$(cat "$work/rc.$rank" 2> /dev/null)" = 2 ] || fail "missing photo: rank $rank did not exit 2"
    done
    grep -q "^process 1 of 2 (on .*center_L01.exr" "$work/bad.log" ||
      { cat "$work/bad.log" >&2; fail "process 1 did not name the missing photo"; }
    [ "$(grep -c "^ivory_solve: 1 of the other 1 process(es) failed where process 0 did not" \
      "$work/bad.log")" -eq 1 ] || { cat "$work/bad.log" >&2; fail "the first process did not say so once"; }
    [ ! -e "$work/bad/fit.json" ] || fail "bad input wrote fit.json"
    ;;
  *)
    fail "unknown mode $mode"
    ;;
esac
echo "PASS: $mode"
