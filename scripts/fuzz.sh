#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, ASan + UBSan, -DEXSHADE_FUZZ=ON) into build-fuzz/ and
# runs them. docs/FUZZING.md describes the harnesses and the measured results.
#   scripts/fuzz.sh --ci            every harness for EXSHADE_FUZZ_SECONDS (default 30) on its seed
#                                   corpus, repeated (at most 4 rounds) until it has run at least
#                                   EXSHADE_FUZZ_MIN_EXECS (10000) inputs; exits 1 on any finding
#                                   (CI, via sanitize.sh)
#   scripts/fuzz.sh --long SECONDS  a long campaign: every harness SECONDS, one after the other,
#                                   under nice -n 19; corpora grow in build-fuzz/corpus/
#   scripts/fuzz.sh --runs N        a long campaign by count: every harness until it has run N
#                                   inputs (libFuzzer -runs), under nice -n 19
#   scripts/fuzz.sh --seeds         rewrites fuzz/corpus/ with make_fuzz_seeds (small valid files)
#   scripts/fuzz.sh --build         only builds
# Pass harness names after the mode to run only those. Findings land in build-fuzz/findings/;
# each run's log in build-fuzz/logs/, and a summary table (executions, findings, peak RSS) is
# printed and written to build-fuzz/summary.md.
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=${1:---ci}
shift || true
SECONDS_PER=${EXSHADE_FUZZ_SECONDS:-30}
MIN_EXECS=${EXSHADE_FUZZ_MIN_EXECS:-10000}  # --ci: at least this many inputs per harness
TARGET_RUNS=0
if [[ "$MODE" == "--long" ]]; then SECONDS_PER=${1:?--long needs SECONDS}; shift; fi
if [[ "$MODE" == "--runs" ]]; then TARGET_RUNS=${1:?--runs needs N}; SECONDS_PER=0; shift; fi
bash scripts/setup.sh
bash scripts/setup.sh --fuzz
if [[ ! -f build-fuzz/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DEXSHADE_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
fi
HARNESSES=(fuzz_vdb fuzz_nifti fuzz_nifti_gz fuzz_nrrd fuzz_nrrd_detached fuzz_raw fuzz_tf_json
           fuzz_colormap_json fuzz_options_prep fuzz_options_render fuzz_options_inspect fuzz_view_request)
if (($# > 0)); then HARNESSES=("$@"); fi
cmake --build build-fuzz -j "${EXSHADE_JOBS:-2}" --target "${HARNESSES[@]}" make_fuzz_seeds
case "$MODE" in
  --build) exit 0 ;;
  --seeds)
    rm -rf build-fuzz/seeds && build-fuzz/fuzz/make_fuzz_seeds build-fuzz/seeds
    for h in build-fuzz/seeds/*/; do
      n=$(basename "$h"); mkdir -p fuzz/corpus/"$n"; cp "$h"/* fuzz/corpus/"$n"/
    done
    echo "seeds written to fuzz/corpus/"; exit 0 ;;
  --ci|--long|--runs) ;;
  *) echo "usage: scripts/fuzz.sh --ci|--long SECONDS|--runs N|--seeds|--build [HARNESS...]" >&2; exit 2 ;;
esac

# detect_leaks=0: OpenVDB's and TBB's process-lifetime singletons are not leaks worth failing on
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:detect_stack_use_after_return=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p build-fuzz/findings build-fuzz/logs build-fuzz/corpus
NICE=()
[[ "$MODE" == "--long" || "$MODE" == "--runs" ]] && NICE=(nice -n 19)
# --ci runs the harnesses EXSHADE_FUZZ_JOBS at a time (default 2: one a core, each harness on
# one core as when they ran one after the other); the campaigns one at a time
if [[ "$MODE" == "--ci" ]]; then JOBS=${EXSHADE_FUZZ_JOBS:-2}; else JOBS=${EXSHADE_FUZZ_JOBS:-1}; fi
[[ "$JOBS" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: EXSHADE_FUZZ_JOBS must be a whole number >= 1 (got '$JOBS')" >&2; exit 2; }
rm -f build-fuzz/logs/*.row build-fuzz/logs/*.failed
# one harness's rounds; its summary row goes to build-fuzz/logs/HARNESS.row, a failure to .failed
run_harness() {
  local h=$1
  corpus=build-fuzz/corpus/$h
  mkdir -p "$corpus"
  log=build-fuzz/logs/$h${MODE#--}.log
  # findings: crashes, sanitizer reports, timeouts (-timeout), out-of-memory (-rss/-malloc_limit_mb);
  # libFuzzer's "slow-unit" files (a run that took >= 10 s of wall time but under the timeout, on
  # a loaded machine) are listed apart. A timeout is wall time, so a starved process (nice 19 on
  # a busy machine) can hit it: each new timeout input is run again alone, and one that finishes
  # within the 10 s there is renamed HARNESS-slow-under-load-* and not counted; the round resumes.
  before=$(ls build-fuzz/findings | grep -Ec "^$h-(crash|timeout|oom|leak)-" || true)
  # -rss_limit_mb / -malloc_limit_mb: no input may take a process past 2 GB;
  # -timeout: none may run 10 s (the harnesses run TBB on one thread)
  # --ci: rounds of SECONDS until the harness has run at least MIN_EXECS inputs (at most 4)
  execs=0 rss=0 rounds=0 spent=0 rc=0 underload=0
  : >"$log"
  round_log=build-fuzz/logs/$h${MODE#--}.round.log
  while :; do
    # --ci: fixed seeds, so CI repeats the run made here (bar the exec count the machine allows);
    # --long, --runs: libFuzzer's random seed, to reach new ground
    seed=() budget=()
    [[ "$MODE" == "--ci" ]] && seed=(-seed=$((rounds + 1)))
    [[ "$MODE" == "--runs" ]] && budget=(-runs=$((TARGET_RUNS - execs)))
    left=$SECONDS_PER
    [[ "$MODE" == "--long" ]] && left=$((SECONDS_PER - spent))
    set +e
    started=$(date +%s)
    "${NICE[@]}" build-fuzz/fuzz/"$h" "$corpus" fuzz/corpus/"$h" "${seed[@]}" "${budget[@]}" \
      -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
      -artifact_prefix=build-fuzz/findings/"$h"- -print_final_stats=1 >"$round_log" 2>&1
    rc=$?
    set -e
    cat "$round_log" >>"$log"
    rounds=$((rounds + 1)); spent=$((spent + $(date +%s) - started))
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$round_log" | grep -o '[0-9]*$' | tail -1 || true)
    r=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$round_log" | grep -o '[0-9]*$' | tail -1 || true)
    execs=$((execs + ${n:-0})); ((${r:-0} > rss)) && rss=${r:-0}
    if ((rc != 0)); then
      # this round's artifacts, from libFuzzer's own lines (names are content hashes, so a file
      # of an earlier campaign may be rewritten: the names in findings/ cannot tell)
      artifacts=$(sed -n 's/.*Test unit written to \(build-fuzz\/findings\/[^ ]*\).*/\1/p' "$round_log" |
                  grep -v -- "-slow-unit-" || true) # slow units are reported apart, never failures
      load_only=0
      if [[ -n "$artifacts" ]] && grep -q "libFuzzer: timeout" "$round_log"; then
        load_only=1
        for f in $artifacts; do
          if [[ "$f" == *-timeout-* ]] && timeout 10 build-fuzz/fuzz/"$h" "$f" >/dev/null 2>&1; then
            mv "$f" "${f/-timeout-/-slow-under-load-}"
            underload=$((underload + 1))
          else
            load_only=0
          fi
        done
      fi
      # only timeouts, each finishing alone within the limit: the machine's load, not the input
      if ((load_only == 1 && rounds < 50)); then
        rc=0
        if [[ "$MODE" == "--runs" ]] && ((execs < TARGET_RUNS)); then continue; fi
        if [[ "$MODE" == "--long" ]] && ((spent < SECONDS_PER)); then continue; fi
        if [[ "$MODE" == "--ci" ]] && ((execs < MIN_EXECS && rounds < 4)); then continue; fi
      fi
      break
    fi
    [[ "$MODE" == "--ci" ]] && ((execs < MIN_EXECS && rounds < 4)) && continue
    break
  done
  after=$(ls build-fuzz/findings | grep -Ec "^$h-(crash|timeout|oom|leak)-" || true)
  slow=$(ls build-fuzz/findings | grep -c "^$h-slow-unit-" || true)
  slow="$slow, $underload slow only under load"
  found=$((after - before))
  if ((rc != 0 || found > 0)); then
    : >build-fuzz/logs/"$h".failed
    echo "fuzz: $h FAILED (exit $rc, $found new finding(s) in build-fuzz/findings/, log $log)" >&2
    tail -40 "$log" >&2
  fi
  echo "| $h | $spent | $execs | $found | $rss | $slow |" >build-fuzz/logs/"$h".row
}
for h in "${HARNESSES[@]}"; do
  while (($(jobs -rp | wc -l) >= JOBS)); do wait -n || true; done
  run_harness "$h" &
done
wait
status=0
summary="| harness | seconds | executions | findings | peak RSS (MB) | slow units (>= 10 s wall) |
|---|---|---|---|---|---|"
for h in "${HARNESSES[@]}"; do
  [[ -f build-fuzz/logs/$h.row ]] || { echo "fuzz: $h did not finish (no summary row)" >&2; status=1; continue; }
  [[ -f build-fuzz/logs/$h.failed ]] && status=1
  summary+="
$(cat build-fuzz/logs/"$h".row)"
done
echo "$summary" | tee build-fuzz/summary.md
exit $status
