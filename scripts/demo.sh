#!/usr/bin/env bash
# Installs what is missing, builds jumpsim (Release, quietly: only errors are shown) and runs
# the main job: the paper's Fig. 5 as a sweep (omega_final, jump height and distance against
# the EPJ spring stiffness, with and without the EPJ; 102 points, well under a second on two
# cores), then draws it and says what to try next. The build folder is $JUMPSIM_BUILD_DIR
# (default build).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
build=${JUMPSIM_BUILD_DIR:-build}
mkdir -p "$build" results
log=$build/demo-build.log
start=$SECONDS
echo "building jumpsim (Release, in $build; the log is $log) ..."
if ! { cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release &&
       cmake --build "$build" -j "$(nproc)" --target jumpsim; } >"$log" 2>&1; then
  grep -E -A3 "error|Error" "$log" | head -n 40 >&2 || tail -n 40 "$log" >&2
  echo "demo: the build failed; the whole log is $log" >&2
  exit 1
fi
echo "built $build/cli/jumpsim in $((SECONDS - start)) s"
echo "== Fig. 5: EPJ stiffness sweep, with and without the EPJ =="
"$build/cli/jumpsim" sweep configs/sweep_stiffness.json
/usr/bin/python3 scripts/plot_sweep.py results/sweep_stiffness.csv --y omega_final jump_height jump_distance --roots \
  --title "Fig. 5: omega_final, jump height and distance against the EPJ stiffness" --out results/fig5_stiffness.png
echo "== Fig. 5 is results/fig5_stiffness.png (the rows: results/sweep_stiffness.csv, its manifest: results/sweep_stiffness.csv.json) =="
echo "try next:"
echo "  $build/cli/jumpsim run configs/prototype.json --set /epj/enabled=false   # one jump without the EPJ"
echo "  $build/cli/jumpsim optimize configs/zero_stiffness.json                # the stiffness that lands without spinning"
