#!/usr/bin/env bash
# Installs what is missing, builds Release and runs the main job: one jump of the prototype
# with and without the EPJ.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DJUMPSIM_BUILD_TESTS=OFF -DJUMPSIM_BUILD_BENCH=OFF >/dev/null
cmake --build build -j "$(nproc)" >/dev/null
mkdir -p results
echo "== prototype with EPJ =="
./build/cli/jumpsim run configs/prototype.json --trajectory results/prototype_epj.csv
echo "== prototype without EPJ (switch never opens) =="
./build/cli/jumpsim run configs/prototype.json --set /epj/enabled=false --trajectory results/prototype_rigid.csv
echo "trajectories: results/prototype_epj.csv, results/prototype_rigid.csv"
