#!/usr/bin/env bash
# Installs what is missing, builds Release and runs the test suite, fuzzes the model loader
# and the study readers for 60 s each (scripts/fuzz.sh, clang), then builds the tests again
# with AddressSanitizer + UndefinedBehaviorSanitizer and runs them once more.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
jobs=$(nproc)

# Options explicit: a build folder configured earlier with the tests off must not run stale ones.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DJUMPSIM_BUILD_TESTS=ON -DJUMPSIM_BUILD_BENCH=ON
cmake --build build -j "$jobs"
(cd build && ctest --output-on-failure -j "$jobs")

bash scripts/fuzz.sh 60

cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJUMPSIM_SANITIZE=ON -DJUMPSIM_BUILD_TESTS=ON -DJUMPSIM_BUILD_BENCH=OFF
cmake --build build-asan -j "$jobs"
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j "$jobs")
