"""Run the SciPy peer (scipy_plant.py) on the Rust run's timeline, compare, time.

    python compare.py OUT_DIR [--fine FINE_DIR] [--adaptive ADAPTIVE_DIR] [--repeats N]

Reads OUT_DIR/run.json and OUT_DIR/rust_trace.csv, written by the Rust example
`peer_timeline` (the timed run, the plant's default 1e-4 s step), integrates the same
timeline with `solve_ivp` BDF and LSODA at rtol 1e-6 (timed: wall time of the
solve_ivp calls only, median of N runs), and a tight reference with LSODA at
rtol 1e-9 (not timed). The metric, for each quantity q over the 1 ms samples t_k
of the whole run:

    error(q) = max_k |q_a(t_k) - q_b(t_k)| / max_k |q_b(t_k)|

Two verdicts, bound 0.5 % for the wheel angle and the pump line, chamber A and
chamber B pressures (the auxiliary line pressure, moved only by clearance leakage in
this run, is reported beside them):
- agreement: the timed Rust run against BDF and against LSODA;
- equations (with --fine): a Rust run at a much finer step (FINE_DIR, 1e-6 s from
  run.sh) against the reference, which tells a difference in the equations from the
  error of the Rust plant's step;
- adaptive agreement (with --adaptive): the Rust plant's error-controlled solver
  (ADAPTIVE_DIR, `peer_timeline --adaptive 1e-3` from run.sh, the default tolerance of
  `sbs simulate --solver adaptive`) against BDF and against LSODA.
Exits 1 if any fails. Prints the tables of docs/performance.md ("Peer: SciPy")
and writes them to OUT_DIR/table.md, the numbers to OUT_DIR/peer.json.
"""

import argparse
import json
import os
import platform
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scipy_plant import N_STATES, Plant  # noqa: E402

RTOL = 1e-6
# Absolute tolerance: RTOL times a nominal magnitude of each state (so a state
# passing through 0 is held to the same absolute accuracy as at its usual size):
# pressures 100 bar, rod 0.1 m and 0.1 m/s, spools 1 and 100 /s, closures 1, motor
# 300 rad/s, reservoir 1 L, vehicle position 10 m, heading 1 rad.
SCALE = np.array([1e7, 1e7, 1e7, 1e7, 0.1, 0.1, 1.0, 100.0, 1.0, 100.0, 1.0, 1.0,
                  300.0, 1e-3, 10.0, 10.0, 1.0])
REF_RTOL = 1e-9  # the tight reference run (LSODA), not timed
BOUND = 0.005  # 0.5 % of the run's peak
CHECKED = ["wheel_angle_rad", "pump_pressure_pa", "chamber_a_pa", "chamber_b_pa"]
REPORTED = CHECKED + ["aux_pressure_pa"]


def read_trace(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def run_peer(plant, run, method, samples, rtol=None):
    """Integrate the timeline segment by segment (restarted at each input change,
    the armatures latched from the segment's currents); return the wall time of the
    solve_ivp calls, the counters, and the state at the sample times."""
    rtol = RTOL if rtol is None else rtol
    timeline = run["timeline"]
    ends = [seg["t_s"] for seg in timeline[1:]] + [run["duration_s"]]
    held = {k: False for k in ("sa", "sb", "aux_left", "aux_right", "v1", "v2")}
    y = plant.initial_state()
    wall = 0.0
    counts = {"steps": 0, "calls": 0, "nfev": 0, "njev": 0, "nlu": 0}
    sols = []
    for seg, t_end in zip(timeline, ends):
        held, cmd = plant.segment_commands(held, seg["inputs"])
        rhs = plant.rhs(seg["inputs"], cmd)

        def f(t, y, rhs=rhs):
            # Every call counted, the finite-difference Jacobians' included (SciPy's
            # own nfev leaves those out for BDF and counts them for LSODA).
            counts["calls"] += 1
            return rhs(t, y)

        t0 = time.perf_counter()
        sol = solve_ivp(f, (seg["t_s"], t_end), y, method=method, rtol=rtol, atol=rtol * SCALE,
                        dense_output=True)
        wall += time.perf_counter() - t0
        if not sol.success:
            raise RuntimeError(f"{method} failed at t = {sol.t[-1]}: {sol.message}")
        counts["steps"] += len(sol.t) - 1
        for key in ("nfev", "njev", "nlu"):
            counts[key] += int(getattr(sol, key))
        sols.append((seg["t_s"], t_end, sol))
        y = sol.y[:, -1]
    # Each sample from the segment it ends or lies in (t0 < t <= t_end).
    states = np.empty((N_STATES, len(samples)))
    for t0, t_end, sol in sols:
        mask = (samples > t0) & (samples <= t_end)
        states[:, mask] = sol.sol(samples[mask])
    return wall, counts, states


def peer_quantities(plant, states):
    return {
        "wheel_angle_rad": Plant.wheel_angle(states[4], plant.r_k),
        "pump_pressure_pa": states[0],
        "aux_pressure_pa": states[1],
        "chamber_a_pa": states[2],
        "chamber_b_pa": states[3],
    }


def agreement(a, ref, t_s):
    """Per quantity: max |a - ref| / max |ref| over the samples, where it is largest,
    and how many samples lie beyond the bound."""
    out = {}
    for name in REPORTED:
        diff = np.abs(a[name] - ref[name])
        peak = np.max(np.abs(ref[name]))
        k = int(np.argmax(diff))
        out[name] = {"error": float(diff[k] / peak), "at_t_s": float(t_s[k]),
                     "samples_beyond_bound": int(np.sum(diff > BOUND * peak)), "samples": int(len(diff))}
    return out


def passes(err):
    return all(err[n]["error"] <= BOUND for n in CHECKED)


def rust_label(r):
    """How a Rust run integrated: its own label, or the fixed step of older run.json files."""
    return r.get("label") or f"fixed step {r['dt_s']:g} s"


def cell(e):
    n = e["samples_beyond_bound"]
    share = f"; {n} of {e['samples']} samples > {BOUND:.1%}" if n > 0 else ""
    return f"{e['error']:.3%} (t = {e['at_t_s']:.3f} s{share})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", help="the timed Rust run (run.json, rust_trace.csv)")
    ap.add_argument("--fine", help="a Rust run at a much finer step, for the equations check")
    ap.add_argument("--adaptive", help="a Rust run with the adaptive solver, compared for its own verdict")
    ap.add_argument("--extra", action="append", default=[],
                    help="another Rust run (other step), timed and compared, not part of a verdict")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each SciPy solver (median)")
    args = ap.parse_args()
    with open(os.path.join(args.out_dir, "run.json")) as fh:
        run = json.load(fh)
    rust = read_trace(os.path.join(args.out_dir, "rust_trace.csv"))
    plant = Plant(run["params"])
    samples = rust["t_s"]
    duration = run["duration_s"]
    r = run["rust"]

    def other_run(path):
        with open(os.path.join(path, "run.json")) as fh:
            other = json.load(fh)
        if other["params"] != run["params"] or other["timeline"] != run["timeline"]:
            raise SystemExit(f"{path}: not the parameters and timeline of {args.out_dir}")
        return other, read_trace(os.path.join(path, "rust_trace.csv"))

    fine_run, fine = other_run(args.fine) if args.fine else (None, None)
    extras = [other_run(path) for path in args.extra]
    adaptive_run, adaptive = other_run(args.adaptive) if args.adaptive else (None, None)

    # The timed peers.
    peers = []
    for method in ("BDF", "LSODA"):
        walls = []
        for _ in range(args.repeats):
            wall, counts, states = run_peer(plant, run, method, samples)
            walls.append(wall)
        peers.append({"method": method, "solver": f"SciPy solve_ivp {method}, rtol {RTOL:g}",
                      "counts": counts, "wall_s": sorted(walls)[len(walls) // 2], "walls_s": walls,
                      "trace": peer_quantities(plant, states)})
    # A tight reference (not timed): LSODA at rtol 1e-9.
    _, ref_counts, ref_states = run_peer(plant, run, "LSODA", samples, rtol=REF_RTOL)
    ref = peer_quantities(plant, ref_states)

    checks = []  # (label, error dict, counts towards the verdict)
    for p in peers:
        checks.append((f"Rust {rust_label(r)} vs {p['method']}", agreement(rust, p["trace"], samples), "agreement"))
    checks.append((f"Rust {rust_label(r)} vs reference", agreement(rust, ref, samples), None))
    if adaptive is not None:
        ar = adaptive_run["rust"]
        for p in peers:
            checks.append((f"Rust {rust_label(ar)} vs {p['method']}", agreement(adaptive, p["trace"], samples),
                           "adaptive"))
        checks.append((f"Rust {rust_label(ar)} vs reference", agreement(adaptive, ref, samples), None))
    for p in peers:
        checks.append((f"{p['method']} rtol {RTOL:g} vs reference", agreement(p["trace"], ref, samples), None))
    for other, trace in extras:
        checks.append((f"Rust {rust_label(other['rust'])} vs reference", agreement(trace, ref, samples), None))
    if fine is not None:
        fr = fine_run["rust"]
        checks.append((f"Rust {rust_label(fr)} vs reference", agreement(fine, ref, samples), "equations"))

    def speed_row(label, steps, evals, jac, wall_s, repeats):
        wall = f"{wall_s * 1e3:.2f} ms" if wall_s < 1.0 else f"{wall_s:.2f} s"
        return (f"| {label} | {steps:,} | {evals:,} | {jac} | {wall} (median of {repeats}) | "
                f"{duration / wall_s:,.1f}× | {wall_s / r['wall_median_s']:,.1f} |")

    lines = [
        f"The plant benchmark's 10 s turn (`crates/sbs-hydraulics/benches/common/scenario.rs`), vehicle "
        f"`{run['vehicle']}`; Python {platform.python_version()}, NumPy {np.__version__}, SciPy "
        f"{scipy.__version__}; SciPy atol = rtol·(state scale), restarted at each of the "
        f"{len(run['timeline'])} input segments.",
        "",
        "| solver | steps | RHS evaluations (with the Jacobians') | Jacobians / LU | wall time | real-time factor "
        "| wall time / Rust's |",
        "| --- | --- | --- | --- | --- | --- | --- |",
        speed_row(f"Rust `sbs-hydraulics`, {rust_label(r)}", r["steps"], r["evaluations"],
                  "analytic, 1 per step", r["wall_median_s"], r["repeats"]),
    ]
    others = ([(adaptive_run, adaptive)] if adaptive is not None else []) + extras
    for other, _ in others + ([(fine_run, fine)] if fine is not None else []):
        fr = other["rust"]
        lines.append(speed_row(f"Rust `sbs-hydraulics`, {rust_label(fr)}", fr["steps"],
                               fr["evaluations"], "analytic, 1 per plant step", fr["wall_median_s"], fr["repeats"]))
    for p in peers:
        c = p["counts"]
        lines.append(speed_row(p["solver"], c["steps"], c["calls"], f"{c['njev']} / {c['nlu']} (finite differences)",
                               p["wall_s"], len(p["walls_s"])))
    lines += [
        "",
        f"Agreement: max over the 1 ms samples of |a − b| / max |b| (reference: LSODA at rtol {REF_RTOL:g}, "
        f"{ref_counts['steps']} steps); bound {BOUND:.1%} for the wheel angle and the pump, A and B pressures "
        "(the aux line pressure reported).",
        "",
        "| quantity | " + " | ".join(label for label, _, _ in checks) + " |",
        "| --- |" + " --- |" * len(checks),
    ]
    for name in REPORTED:
        lines.append(f"| {name} | " + " | ".join(cell(e[name]) for _, e, _ in checks) + " |")
    verdicts = []
    failed = False
    for kind, what in (("agreement", f"the timed Rust run ({rust_label(r)}) agrees with BDF and LSODA"),
                       ("adaptive", "the adaptive Rust run agrees with BDF and LSODA"),
                       ("equations", "the fine-step Rust run agrees with the reference (same equations)")):
        rows = [e for _, e, k in checks if k == kind]
        if not rows:
            continue
        ok = all(passes(e) for e in rows)
        failed |= not ok
        verdicts.append(f"{'PASS' if ok else 'FAIL'}: {what} within {BOUND:.1%} of peak")
    table = "\n".join(lines)
    print(table)
    print()
    print("\n".join(verdicts))
    with open(os.path.join(args.out_dir, "table.md"), "w") as fh:
        fh.write(table + "\n\n" + "\n".join(verdicts) + "\n")
    with open(os.path.join(args.out_dir, "peer.json"), "w") as fh:
        json.dump({"rust": r, "fine": fine_run["rust"] if fine_run else None,
                   "adaptive": adaptive_run["rust"] if adaptive_run else None,
                   "extra": [o["rust"] for o, _ in extras], "bound": BOUND,
                   "peers": [{k: v for k, v in p.items() if k != "trace"} for p in peers],
                   "checks": [{"label": label, "errors": e, "verdict": k} for label, e, k in checks],
                   "verdicts": verdicts}, fh, indent=2)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
