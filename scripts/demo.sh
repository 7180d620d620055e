#!/usr/bin/env bash
# Installs what is missing, builds Release and runs the main job: the paper's Fig. 5 as a
# sweep (omega_final, jump height and distance against the EPJ spring stiffness, with and
# without the EPJ; 102 points, well under a second on two cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DJUMPSIM_BUILD_TESTS=OFF -DJUMPSIM_BUILD_BENCH=OFF >/dev/null
cmake --build build -j "$(nproc)" >/dev/null
echo "== Fig. 5: EPJ stiffness sweep, with and without the EPJ =="
./build/cli/jumpsim sweep configs/sweep_stiffness.json
echo "== first rows of results/sweep_stiffness.csv (manifest: results/sweep_stiffness.csv.json) =="
head -n 4 results/sweep_stiffness.csv
