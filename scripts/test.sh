#!/usr/bin/env bash
# make test's pytest, in two lanes that share the machine without spoiling each other's timing:
#   compute   the tests that only compute (closed loops, models, tracks, a cluster): every core,
#             at nice 15, so that it takes only what the other lane leaves;
#   realtime  the tests that run a live server in realtime, a network or a real Chromium, one at
#             a time (they mostly wait on the wall clock: 0.6 of a core on average); the loop of
#             their server keeps realtime beside the other lane, which yields to it (the tests
#             that measure the realtime factor under a flood pass with it at 1.00 here).
# Each lane writes its own log; a lane's log is printed when it ends, whole if it failed.
# Arguments go to every lane (test files, -k ...): a lane that selects none of them passes.
set -uo pipefail
cd "$(dirname "$0")/.."
PYTEST=${PYTEST:-.venv/bin/pytest}
logs=$(mktemp -d "${TMPDIR:-/tmp}/biped-teleop-tests.XXXXXX")
start=$SECONDS

lane() {  # lane NAME PYTEST-ARGS...: run pytest in the background, its log in $logs/NAME.log
    local name=$1
    shift
    "$@" "${args[@]}" -q -p no:cacheprovider --basetemp="$logs/$name" >"$logs/$name.log" 2>&1 &
    pids[$name]=$!
}

report() {  # report NAME STATUS: the lane's summary line, or its whole log when it failed
    local name=$1 status=$2
    if [ "$status" -eq 0 ] || [ "$status" -eq 5 ]; then  # 5: no test selected
        echo "== $name: $(tail -n 1 "$logs/$name.log") (at $((SECONDS - start)) s)"
    else
        echo "== $name FAILED (exit $status, at $((SECONDS - start)) s):"
        cat "$logs/$name.log"
    fi
}

args=("$@")
declare -A pids
lane compute nice -n 15 "$PYTEST" -n auto --dist loadfile -m "not serial"  # a module per worker: its fixtures once
lane realtime "$PYTEST" -m serial --durations=12  # the slowest in its log: this lane is the suite's critical path
failed=0
for name in compute realtime; do
    wait "${pids[$name]}"
    status=$?
    report "$name" "$status"
    [ "$status" -eq 0 ] || [ "$status" -eq 5 ] || failed=1
done
echo "== the suite took $((SECONDS - start)) s (logs in $logs)"
exit $failed
