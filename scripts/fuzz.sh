#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz with clang (AddressSanitizer and
# UndefinedBehaviorSanitizer on every library) and runs each for SECONDS (default 60) on a
# seed corpus of configs/: fuzz_model on the models, fuzz_study on the studies. Fails on any
# crash, leak, undefined behaviour, hang (over 10 s for one input) or exception other than
# the input error. Findings are written to build-fuzz/findings/.
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
jobs=$(nproc)
build=build-fuzz

CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJUMPSIM_FUZZ=ON \
  -DJUMPSIM_BUILD_TESTS=OFF -DJUMPSIM_BUILD_BENCH=OFF >/dev/null
if ! cmake --build "$build" -j "$jobs" --target fuzz_model fuzz_study >"$build/build.log" 2>&1; then
  cat "$build/build.log"; exit 1
fi

corpus="$build/corpus"
rm -rf "$corpus"
mkdir -p "$corpus/model" "$corpus/study" "$build/findings"
for f in configs/*.json; do
  if grep -q '"bodies"' "$f"; then cp "$f" "$corpus/model/"; else cp "$f" "$corpus/study/"; fi
done

status=0
for target in model study; do
  echo "fuzz_$target: ${seconds} s on $(ls "$corpus/$target" | wc -l) seed files"
  if ! ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
       "$build/tests/fuzz/fuzz_$target" "$corpus/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -artifact_prefix="$build/findings/$target-" -print_final_stats=1 >"$build/fuzz_$target.log" 2>&1; then
    echo "fuzz_$target: FAILED (log: $build/fuzz_$target.log, input: $build/findings/)"
    tail -40 "$build/fuzz_$target.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|Done" "$build/fuzz_$target.log" | tail -2
  fi
done
exit $status
