#!/usr/bin/env bash
# strata's defaults against VTK's ProjectedTetrahedra on the ParaView-style scene of the default matrix,
# in interleaved rounds: each round renders the matrix's `paraview | defaults` entry (1 warm-up and 5 timed
# frames, a degree apart) and then VTK's re-renders of the same moving view (vtk_peer.py), so that a noisy
# spell on a shared host falls on both. Each round's results are kept; bench/summarize_vtk_race.py takes
# the medians over rounds and writes bench/results/paraview-vtk.md.
# Usage: bench/vtk_race.sh [STRATA] [ROUNDS]   (under a display: it starts xvfb-run for VTK itself)
set -euo pipefail
strata=${1:-build/strata}
rounds=${2:-5}
out=out/vtk-race
mkdir -p "$out"
for ((k = 1; k <= rounds; k++)); do
  echo "== round $k of $rounds" >&2
  "$strata" bench configs/bench/default.toml -o "$out/bench" --only "paraview | defaults" --force
  xvfb-run -a /usr/bin/python3 bench/vtk_peer.py "$out/bench" 5 --scene paraview --mapper ProjectedTetrahedra
  cp "$out/bench/results.json" "$out/strata-$k.json"
  cp "$out/bench/vtk.json" "$out/vtk-$k.json"
done
/usr/bin/python3 bench/summarize_vtk_race.py "$out" "$rounds" > bench/results/paraview-vtk.md
echo "wrote bench/results/paraview-vtk.md" >&2
