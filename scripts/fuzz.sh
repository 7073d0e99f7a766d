#!/bin/sh
# `make fuzz`: builds the libFuzzer targets of tests/fuzz in $FUZZ_BUILD (clang, address and
# undefined-behaviour sanitizers) and runs each for $FUZZ_SECONDS seconds, starting from its seed
# corpus tests/fuzz/corpus/<target>/. New inputs go to $FUZZ_BUILD/corpus/<target>/, crashing
# inputs to $FUZZ_BUILD/findings/, one log per target to $FUZZ_BUILD/logs/. Exit status 1 if a
# target found something. $FUZZ_TIMEOUT (default 60) is libFuzzer's per-input limit in wall-clock
# seconds: on a loaded or niced machine an input can wait for the CPU far longer than it runs, so
# rerun a reported timeout alone (build-fuzz/fuzz/<target> <input>) before taking it for a hang.
#   FUZZ_SECONDS=600 FUZZ_TARGETS="fuzz_plan fuzz_config" make fuzz
set -eu
BUILD=${FUZZ_BUILD:-build-fuzz}
SECONDS_EACH=${FUZZ_SECONDS:-60}
TIMEOUT=${FUZZ_TIMEOUT:-60}
JOBS=${JOBS:-$(nproc)}
ALL="fuzz_config fuzz_plan fuzz_checkpoint fuzz_state_csv fuzz_lammps_data fuzz_frame_csv fuzz_h5md
fuzz_vtk fuzz_pvd fuzz_lammps_dump"
TARGETS=${FUZZ_TARGETS:-$ALL}
SRC=$(cd "$(dirname "$0")/.." && pwd)

cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DSHIELDS_FUZZ=ON -DSHIELDS_BUILD_TESTS=OFF \
  -DSHIELDS_BUILD_BENCH=OFF -DSHIELDS_MPI=OFF -DSHIELDS_OPENMP=OFF ${FUZZ_CMAKE_FLAGS:-} >/dev/null
# shellcheck disable=SC2086
cmake --build "$BUILD" -j "$JOBS" --target $TARGETS

status=0
mkdir -p "$BUILD/findings" "$BUILD/logs"
for t in $TARGETS; do
  mkdir -p "$BUILD/corpus/$t"
  log="$BUILD/logs/$t.log"
  # libhdf5 (C) asks malloc for absurd sizes when a corrupt header says so and handles the NULL
  # that glibc returns; ASan aborts on such a request unless told to return NULL as glibc does.
  # C++ allocations (operator new) still abort, so oversized allocations of shields are found.
  # Its leak reports likewise name only libhdf5 frames and vanish when the input is replayed
  # alone (the library's global state allocated on its first error), so they are off for it.
  asan=${ASAN_OPTIONS:-}
  leaks=1
  if [ "$t" = fuzz_h5md ]; then
    asan="allocator_may_return_null=1${asan:+:$asan}"
    leaks=0
  fi
  before=$(ls "$BUILD/findings" | grep -c "^$t-" || true)
  if ASAN_OPTIONS="$asan" "$BUILD/fuzz/$t" -detect_leaks="$leaks" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout="$TIMEOUT" \
      -print_final_stats=1 -artifact_prefix="$BUILD/findings/$t-" \
      "$BUILD/corpus/$t" "$SRC/tests/fuzz/corpus/$t" >"$log" 2>&1; then
    result="no finding"
  else
    result="FINDING (see $log and $BUILD/findings/)"
    status=1
  fi
  # An artifact written without a failing exit (a process forked by the target) counts too.
  if [ "$(ls "$BUILD/findings" | grep -c "^$t-" || true)" != "$before" ]; then
    result="FINDING (see $log and $BUILD/findings/)"
    status=1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  secs=$(sed -n 's/^stat::.*//;s/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\2/p' "$log" | tail -n 1)
  echo "$t: ${runs:-?} executions in ${secs:-$SECONDS_EACH} s, $result"
done
exit $status
