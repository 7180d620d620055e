#!/usr/bin/env bash
# Reproduces the seed paper (issue 5): runs every study on configs/prototype.json, draws the
# figures into docs/figures/ and writes the generated report docs/reproduction.md (and its
# machine-readable twin docs/reproduction.json, which tests/test_reproduction.cpp checks).
# Run scripts/reproduce.sh --help for the steps and options.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: scripts/reproduce.sh [--calibrate] [--threads N] [--no-deps] [--help]

Reproduces the seed paper (Li et al., EPJ) with jumpsim, from any working directory:

  0. (only with --calibrate; it takes long) jumpsim optimize configs/calibrate_prototype.json
     -> results/calibrate_prototype.json and the fitted model results/calibrate_prototype.model.json
     (configs/prototype.json is NOT replaced; the report compares the fit with it)
  1. the jump with and without the EPJ: jumpsim run configs/prototype.json --json --trajectory
     -> results/run_epj.{json,csv}, results/run_no_epj.{json,csv}; and at the paper's three zero
     crossings (one value each) -> results/run_k_zero.json, run_x_zero.json, run_y_zero.json
  2. the sweeps configs/sweep_stiffness.json, sweep_joint_x.json, sweep_joint_y.json,
     sweep_grid_xyk.json, robustness.json -> results/<study>.csv and .csv.json (manifests)
  3. the zero crossings configs/zero_stiffness.json, zero_joint_x.json, zero_joint_y.json
     -> results/zero_*.json; the design curve configs/trace_k_vs_x.json -> results/trace_k_vs_x.{json,csv}
  4. the figures (scripts/plot_sweep.py, scripts/plot_trajectory.py) -> docs/figures/*.png
  5. the report (scripts/report.py) -> docs/reproduction.md and docs/reproduction.json

Options:
  --calibrate   also run step 0 first (a global multi-start fit: minutes, not seconds)
  --threads N   threads for jumpsim sweep/optimize (default: OMP_NUM_THREADS, else every core)
  --no-deps     do not run scripts/deps.sh (the Debian packages check)
  -h, --help    this text

Environment: JUMPSIM_BUILD_DIR (default: build, relative to the repository) is the CMake build
folder; it is configured as Release (tests and benchmarks off) if it has no CMakeCache.txt, and
jumpsim is (re)built there if needed. Plots and the report run with Debian's /usr/bin/python3,
which sees python3-matplotlib (another python3 first on PATH may not); scripts/deps.sh installs it.
EOF
}

calibrate=0
deps=1
threads=()
while [ $# -gt 0 ]; do
  case "$1" in
    --calibrate) calibrate=1 ;;
    --no-deps) deps=0 ;;
    --threads)
      [ $# -ge 2 ] || { echo "reproduce.sh: --threads needs a value" >&2; exit 2; }
      threads=(--threads "$2"); shift ;;
    --threads=*) threads=(--threads "${1#--threads=}") ;;
    -h|--help) usage; exit 0 ;;
    *) echo "reproduce.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build="${JUMPSIM_BUILD_DIR:-build}"
py=/usr/bin/python3

step() { echo "== $* ==" >&2; }

# Build (as scripts/demo.sh: the Debian packages, then a Release build; only what is missing).
[ "$deps" -eq 1 ] && bash scripts/deps.sh
if [ ! -f "$build/CMakeCache.txt" ]; then
  step "configuring $build (Release)"
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DJUMPSIM_BUILD_TESTS=OFF -DJUMPSIM_BUILD_BENCH=OFF >/dev/null
fi
build_type="$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")"
[ "$build_type" = Release ] || echo "reproduce.sh: note: $build is a '${build_type:-default}' build, not Release (slower)" >&2
step "building jumpsim in $build"
cmake --build "$build" --target jumpsim -j "$(nproc)" >/dev/null
jumpsim="$build/cli/jumpsim"
"$py" -c "import matplotlib, numpy" 2>/dev/null || {
  echo "reproduce.sh: $py cannot import matplotlib/numpy: install python3-matplotlib (scripts/deps.sh)" >&2; exit 2; }

mkdir -p results docs/figures
model=configs/prototype.json

if [ "$calibrate" -eq 1 ]; then
  step "0. calibration: jumpsim optimize configs/calibrate_prototype.json (long)"
  "$jumpsim" optimize configs/calibrate_prototype.json "${threads[@]}" --out results/calibrate_prototype.json
fi

step "1. the jump with and without the EPJ"
"$jumpsim" run "$model" --json --trajectory results/run_epj.csv >results/run_epj.json
"$jumpsim" run "$model" --set /epj/enabled=false --json --trajectory results/run_no_epj.csv >results/run_no_epj.json
# the baseline with one value at each of the paper's zero crossings (the report checks their EPJ)
"$jumpsim" run "$model" --set /epj/stiffness=1566 --json >results/run_k_zero.json
"$jumpsim" run "$model" --set /epj/joint_x=0.03035 --json >results/run_x_zero.json
"$jumpsim" run "$model" --set /epj/joint_y=0.0037 --json >results/run_y_zero.json

step "2. sweeps"
for s in sweep_stiffness sweep_joint_x sweep_joint_y sweep_grid_xyk robustness; do
  "$jumpsim" sweep "configs/$s.json" "${threads[@]}" --out "results/$s.csv" --quiet
done

step "3. zero crossings and the design curve k*(joint_x)"
for s in zero_stiffness zero_joint_x zero_joint_y trace_k_vs_x; do
  "$jumpsim" optimize "configs/$s.json" "${threads[@]}" --out "results/$s.json"
done

# The baseline values of the prototype, for the slices and the paper's marks.
value() { "$py" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["epj"][sys.argv[2]])' "$model" "$1"; }
k0="$(value stiffness)"; x0="$(value joint_x)"; y0="$(value joint_y)"
# --vline marks for the paper's value and the prototype's (one mark when they coincide)
marks() { if "$py" -c 'import sys; sys.exit(abs(float(sys.argv[1]) - float(sys.argv[2])) > 1e-12)' "$1" "$2"; then
            echo "--vline=$1:paper = prototype"; else echo "--vline=$1:paper"; echo "--vline=$2:prototype"; fi; }
mapfile -t xmarks < <(marks 0.03035 "$x0")
mapfile -t ymarks < <(marks 0.0037 "$y0")
mapfile -t kmarks < <(marks 1566 "$k0")

step "4. figures -> docs/figures"
plot_sweep=(env MPLBACKEND=Agg "$py" scripts/plot_sweep.py)
env MPLBACKEND=Agg "$py" scripts/plot_trajectory.py results/run_epj.csv results/run_no_epj.csv --model "$model" \
  --events results/run_epj.json --events results/run_no_epj.json --label "with EPJ" --label "without EPJ" \
  --title "Fig. 3: the jump with and without the EPJ" --out docs/figures/fig3_trajectory.png
"${plot_sweep[@]}" results/sweep_joint_x.csv --y omega_final --roots "${xmarks[@]}" \
  --title "Fig. 4(a): omega_final against joint x" --out docs/figures/fig4_joint_x.png
"${plot_sweep[@]}" results/sweep_joint_y.csv --y omega_final --roots "${ymarks[@]}" \
  --title "Fig. 4(b): omega_final against joint y" --out docs/figures/fig4_joint_y.png
"${plot_sweep[@]}" results/sweep_stiffness.csv --y omega_final jump_height jump_distance --roots "${kmarks[@]}" \
  --title "Fig. 5: omega_final, jump height and distance against the EPJ stiffness" --out docs/figures/fig5_stiffness.png
"${plot_sweep[@]}" results/sweep_grid_xyk.csv --heatmap joint_x stiffness --y omega_final --where "joint_y=$y0" \
  --overlay results/trace_k_vs_x.csv --overlay-label "k*(joint_x), trace_k_vs_x" \
  --title "Non-flipping design curve k*(joint_x) on omega_final (joint y held)" --out docs/figures/k_vs_joint_x.png
"${plot_sweep[@]}" results/sweep_grid_xyk.csv --heatmap joint_x joint_y --y omega_final --where "stiffness=$k0" \
  --title "omega_final over joint x and y (stiffness held)" --out docs/figures/heatmap_xy.png
"${plot_sweep[@]}" results/robustness.csv --hist --y landing_pitch \
  --title "Landing pitch under manufacturing scatter (robustness.json)" --out docs/figures/landing_pitch_robustness.png
"${plot_sweep[@]}" results/sweep_grid_xyk.csv --heatmap joint_x joint_y --y landing_pitch --where "stiffness=$k0" \
  --title "Landing pitch over joint x and y (stiffness held)" --out docs/figures/landing_pitch_xy.png

step "5. report -> docs/reproduction.md, docs/reproduction.json"
report_args=()
[ "$calibrate" -eq 1 ] && report_args=(--calibration results/calibrate_prototype.json)
"$py" scripts/report.py --results results --model "$model" "${report_args[@]}" \
  --md docs/reproduction.md --json docs/reproduction.json --figures docs/figures
echo "wrote docs/reproduction.md, docs/reproduction.json and docs/figures/*.png" >&2
