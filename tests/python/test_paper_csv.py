"""Scenario A through fmpy: the FMU, fed the harness's kinematics, gives the harness's Δτ and d.

The Rust harness runs the (6, 100, -15) scenario A with the library's Rust API in the loop and
writes its CSV (q, dq of both arms at every guard sample, and what the guard answered). This
test replays those inputs into fmu/DualArmGuard.fmu with fmpy, one doStep per communication
step, and compares the FMU's outputs with the CSV's.
"""

import csv
import os
import subprocess
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FMU = ROOT / "fmu" / "DualArmGuard.fmu"
RUN = "A_impedance"


@pytest.fixture(scope="module")
def harness_csv():
    out = Path(tempfile.mkdtemp(prefix="paper-csv-"))
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run(
        [cargo, "run", "--quiet", "--release", "-p", "dual-arm-guard-harness", "--bin", "paper", "--",
         "--rust", "--only", RUN, "--out", str(out)],
        cwd=ROOT, check=True,
    )
    with open(out / f"{RUN}.csv", newline="") as f:
        return [row for row in csv.DictReader(f) if row["sampled"] == "1"]


def scenario():
    import json
    text = (ROOT / "fmu" / "harness" / "scenarios" / "paper.json").read_text()
    doc = json.loads(text)
    guard = dict(doc["defaults"]["guard"])
    for run in doc["runs"]:
        if run["name"] == RUN:
            guard.update(run.get("guard", {}))
    return guard


@pytest.mark.skipif(not FMU.is_file(), reason="build the FMU first (cargo fmu)")
def test_fmu_replays_the_harness_guard_exactly(harness_csv):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(FMU))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    guard = scenario()
    params = {"k1": guard["k"][0], "k2": guard["k"][1], "k3": guard["k"][2],
              "d0": guard["d0"], "force_cap": guard["force_cap"],
              "ddf_time_constant": guard["ddf_time_constant"]}
    if "mass_ratio_limit" in guard:
        params["mass_ratio_limit"] = guard["mass_ratio_limit"]
    missing = [n for n in params if n not in vr]
    assert not missing, f"the FMU lacks parameters the scenario sets: {missing}"

    unzip = extract(str(FMU))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="paper")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[n] for n in params], list(params.values()))
        fmu.exitInitializationMode()

        inputs = [(f"arm{a}.{k}[{j}]", f"{k}{a}_{j}") for a in (1, 2) for k in ("q", "dq") for j in range(1, 7)]
        outputs = [(f"arm{a}.dtau[{j}]", f"dtau{a}_{j}") for a in (1, 2) for j in range(1, 7)]
        outputs.append(("distance", "d"))
        in_vr = [vr[n] for n, _ in inputs]
        out_vr = [vr[n] for n, _ in outputs]
        h = guard["comm_step"]
        worst = 0.0
        for row in harness_csv:
            t = float(row["t"])
            fmu.setReal(in_vr, [float(row[c]) for _, c in inputs])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            got = fmu.getReal(out_vr)
            for (name, col), g in zip(outputs, got):
                want = float(row[col])
                err = abs(g - want)
                worst = max(worst, err)
                assert err <= 1e-9 + 1e-9 * abs(want), f"t = {t}: {name} = {g}, harness {want}"
        assert len(harness_csv) > 1000 and worst < 1e-6
    finally:
        fmu.terminate()
        fmu.freeInstance()
