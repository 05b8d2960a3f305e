#!/usr/bin/env bash
# The SciPy peer, side by side with the Rust plant (issue 17 item 5; docs/performance.md,
# "Peer: SciPy"). One command on a fresh machine with Rust (cargo) and Python ≥ 3.11 (NumPy 2.4, SciPy 1.17):
#
#     benches/peers/run.sh
#
# 1. creates its own virtual environment from PyPI (numpy, scipy: requirements.txt) in
#    target/peers/venv, once;
# 2. builds and runs the Rust example `peer_timeline` in release: the plant on the 10 s
#    benchmark turn at its default 1e-4 s step (timed, median of 31), at 1e-5 s (for
#    the accuracy against the step), at 1e-6 s (the equations check) and with the
#    adaptive solver at its default rtol 1e-3, with its Richardson pair and with its
#    Rosenbrock-W step ROS34PW2 (timed, median of 31 each); each writes
#    its trace and the parameters it used;
# 3. checks the SciPy peer (scipy_plant.py) against closed forms (test_scipy_plant.py), then
#    runs it with solve_ivp BDF and LSODA at rtol 1e-6 on the same timeline and parameters,
#    compares (compare.py), prints the tables.
# Exit status 1 if an agreement check fails (see compare.py), 0 if all pass.
# Not part of CI's test command. Outputs: target/peers/ (PEER_OUT to change),
# Python: PYTHON (default python3); REPEATS: SciPy timed runs (default 5).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${PEER_OUT:-$root/target/peers}
python=${PYTHON:-python3}
venv=$out/venv
mkdir -p "$out"

# (Re)made when missing or when requirements.txt changed since it was made.
if ! cmp -s "$here/requirements.txt" "$venv/requirements.txt" || ! "$venv/bin/python" -c "import numpy, scipy" 2>/dev/null; then
  echo "== creating $venv (numpy, scipy from PyPI)"
  rm -rf "$venv"
  "$python" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  "$venv/bin/python" -m pip install --quiet -r "$here/requirements.txt"
  cp "$here/requirements.txt" "$venv/requirements.txt"
fi

echo "== Rust plant (release build of sbs-sim's example peer_timeline)"
cd "$root"
cargo build --quiet --release -p sbs-sim --example peer_timeline
run_rust() { cargo run --quiet --release -p sbs-sim --example peer_timeline -- "$@"; }
run_rust --out "$out/dt1e-4" --dt 1e-4 --repeats 31
run_rust --out "$out/dt1e-5" --dt 1e-5 --repeats 5
run_rust --out "$out/dt1e-6" --dt 1e-6 --repeats 3
run_rust --out "$out/adaptive" --adaptive 1e-3 --repeats 31
run_rust --out "$out/ros34pw2" --adaptive 1e-3 --method ros34pw2 --repeats 31

echo "== SciPy peer: its own checks against closed forms (test_scipy_plant.py)"
(cd "$here" && PEER_RUN_JSON="$out/dt1e-4/run.json" "$venv/bin/python" -B -m unittest -q test_scipy_plant)

echo "== SciPy peer against the Rust plant"
"$venv/bin/python" -B "$here/compare.py" "$out/dt1e-4" --extra "$out/dt1e-5" --extra "$out/ros34pw2" --fine "$out/dt1e-6" --adaptive "$out/adaptive" --repeats "${REPEATS:-5}"
