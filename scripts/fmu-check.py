#!/usr/bin/env python3
"""The FMU checked by a third party, FMPy (issue 12; docs/fmu.md).

Runs on a clean clone: builds `sbs` (and with it the FMU's library), makes its own
virtual environment under target/fmu-check/venv and installs FMPy there from PyPI,
then:

1. `fmpy.validation.validate_fmu` on `sbs fmu export`'s FMU finds no problem;
2. FMPy simulates a turn-and-return with the input CSV of `sbs fmu crosscheck`, and
   every output equals `sbs simulate turn-and-return --solver fixed`'s trace to 1e-9 relative (all
   but driver_power_w, see docs/fmu.md);
3. `hydraulics.relief_pressure_bar` set through FMPy's start_values gives the run of
   the same change in a vehicle file (and a different run from the default);
4. get/set state: 2 s, save, 2 s more, restore, the same 2 s again: identical.

Usage: python3 scripts/fmu-check.py   (exit 0 when every check passes)
"""
import csv
import math
import os
import subprocess
import sys
import venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORK = os.path.join(ROOT, "target", "fmu-check")
VENV = os.path.join(WORK, "venv")
PY = os.path.join(VENV, "bin", "python")
FMPY = "fmpy==0.3.32"
RELIEF_KEY = "hydraulics.relief_pressure_bar"
LOW_RELIEF_BAR = 75.0
REL_TOL = 1e-9


def run(*args, **kw):
    print("+", " ".join(args), flush=True)
    subprocess.run(args, check=True, cwd=ROOT, **kw)


def outside():
    """Build, export, simulate with sbs; then run the FMPy checks in the venv."""
    os.makedirs(WORK, exist_ok=True)
    if not os.path.exists(PY):
        venv.create(VENV, with_pip=True)
    run(PY, "-m", "pip", "install", "--quiet", FMPY)
    run("cargo", "build", "--release", "--quiet", "-p", "sbs-cli")
    sbs = os.path.join(ROOT, "target", "release", "sbs")
    fmu = os.path.join(WORK, "sbs.fmu")
    run(sbs, "fmu", "export", "--out", fmu)
    run(sbs, "fmu", "crosscheck", "--out", os.path.join(WORK, "xc"))
    # the FMU steps the fixed 0.1 ms plant: compare with sbs simulate on that step
    run(sbs, "simulate", "turn-and-return", "--solver", "fixed", "--out", os.path.join(WORK, "sim"))
    # the same relief change in a vehicle file
    shown = subprocess.run([sbs, "vehicle", "show"], check=True, capture_output=True, text=True).stdout
    lines, changed = [], 0
    section = ""
    for line in shown.splitlines():
        if line.startswith("["):
            section = line.split("]")[0][1:]
        if section == "hydraulics" and line.startswith("relief_pressure_bar ="):
            line = f"relief_pressure_bar = {LOW_RELIEF_BAR}"
            changed += 1
        lines.append(line)
    assert changed == 1, "the vehicle file has one hydraulics.relief_pressure_bar"
    low = os.path.join(WORK, "low-relief.toml")
    with open(low, "w") as f:
        f.write("\n".join(lines) + "\n")
    run(sbs, "simulate", "turn-and-return", "--solver", "fixed", "--vehicle", low, "--out", os.path.join(WORK, "sim-low"))
    run(PY, os.path.abspath(__file__), "--inside")


def read_trace(path):
    """sbs simulate's trace.csv as {column: [float]}: booleans 0/1, an empty was_deg
    NaN, diag as the number of codes (the FMU's diag_count)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for name in rows[0]:
        if name == "diag":
            out["diag_count"] = [len([c for c in r["diag"].split(";") if c]) for r in rows]
        else:
            out[name] = [float(r[name]) if r[name] != "" else math.nan for r in rows]
    return out


def same(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= REL_TOL * max(abs(a), abs(b)) + 1e-300


def compare(result, trace, what):
    names = [n for n in result.dtype.names if n != "time" and n != "driver_power_w"]
    assert len(result) == len(trace["t_s"]), f"{what}: {len(result)} points, sbs simulate {len(trace['t_s'])}"
    worst = 0
    for n in names:
        got = [float(x) for x in result[n]]
        want = trace[n]
        bad = [i for i, (g, w) in enumerate(zip(got, want)) if not same(g, w)]
        if bad:
            i = bad[0]
            raise AssertionError(f"{what}: {n} at t = {trace['t_s'][i]} s: FMU {got[i]}, sbs simulate {want[i]}")
        worst += 1
    print(f"ok: {what}: {worst} outputs x {len(result)} points equal sbs simulate to {REL_TOL} relative")


def inside():
    import numpy as np
    from fmpy import read_model_description, extract, simulate_fmu
    from fmpy.fmi2 import FMU2Slave
    from fmpy.util import read_csv
    from fmpy.validation import validate_fmu

    fmu = os.path.join(WORK, "sbs.fmu")
    problems = validate_fmu(fmu)
    assert problems == [], f"validate_fmu: {problems}"
    print("ok: fmpy.validation.validate_fmu: no problems")

    xc = os.path.join(WORK, "xc", "fmus", "2.0", "cs", "linux64", "sbs")
    (version,) = os.listdir(xc)
    model_dir = os.path.join(xc, version, "SteerBySwitch")
    signals = read_csv(os.path.join(model_dir, "SteerBySwitch_in.csv"))
    opts = dict(stop_time=6.0, step_size=1e-3, output_interval=1e-3, input=signals)

    base = read_trace(os.path.join(WORK, "sim", "trace.csv"))
    result = simulate_fmu(fmu, **opts)
    compare(result, base, "turn-and-return")

    low = read_trace(os.path.join(WORK, "sim-low", "trace.csv"))
    result_low = simulate_fmu(fmu, start_values={RELIEF_KEY: LOW_RELIEF_BAR}, **opts)
    compare(result_low, low, f"{RELIEF_KEY} = {LOW_RELIEF_BAR} through start_values")
    peak, peak_low = max(base["pump_pressure_bar"]), max(result_low["pump_pressure_bar"])
    assert peak_low < peak - 10, f"the lower relief shows: peak {peak_low} bar against {peak} bar"
    print(f"ok: peak pump pressure {peak:.1f} bar -> {peak_low:.1f} bar")

    # get/set state, through FMPy's low-level API
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    unzipped = extract(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="state")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    lever = dict(zip((round(t * 1000) for t in signals["time"]), signals["lever_travel_mm"]))
    dt = 1e-3

    def advance(k0, n):
        rows = []
        for k in range(k0, k0 + n):
            slave.setReal([vr["lever_travel_mm"]], [float(lever[k])])
            slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            rows.append(slave.getReal(outputs))
        return np.array(rows)

    advance(0, 2000)
    state = slave.getFMUstate()
    first = advance(2000, 2000)
    slave.setFMUstate(state)
    again = advance(2000, 2000)
    slave.freeFMUstate(state)
    slave.terminate()
    slave.freeInstance()
    assert first.shape == again.shape
    assert np.array_equal(first, again, equal_nan=True), "restored state repeats the run"
    assert not np.array_equal(first[0], first[-1], equal_nan=True), "the 2 s after the save change something"
    print("ok: get/set FMU state: 2 s after a restore repeat the 2 s after the save bit for bit")
    print("FMU check passed")


if __name__ == "__main__":
    if "--inside" in sys.argv:
        inside()
    else:
        outside()
