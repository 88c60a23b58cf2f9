"""The FMU in libcosim (through libcosimpy), a real co-simulation master, over scenario A:
its trace must agree with the Rust API and with fmpy's."""

import numpy as np
from fmpy import read_model_description
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from conftest import COMPARED_REALS, INPUTS, MEASURED


def test_libcosim_matches_the_rust_api_and_fmpy_on_scenario_a(fmu_path, reference, fmpy_trace):
    # libcosim instantiates with loggingOn and prints every trace line at its debug level.
    log_output_level(CosimLogLevel.WARNING)
    vr = {v.name: v.valueReference for v in read_model_description(fmu_path).modelVariables}
    inputs = [vr[n] for n in INPUTS]
    outputs = [vr[n] for n in COMPARED_REALS]
    h_ns = round(reference.step * 1e9)
    assert h_ns / 1e9 == reference.step, "the reference step must be whole nanoseconds"

    execution = CosimExecution.from_step_size(step_size=h_ns)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="guard"))
    override = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=override)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)

    # libcosim applies an override in its next step, before fmi2DoStep(t_k, h), and the
    # observer reads the outputs after it: row k is the guard's response to sample k's
    # inputs, the Rust API's sample k (the one-step lag shows in the time stamp, t_{k+1}).
    rows = []
    for k in range(len(reference.time) - 1):
        assert override.slave_real_values(index, inputs, list(reference.data[k, 1:25]))
        assert execution.step()
        rows.append(observer.last_real_values(index, outputs))
    trace = np.array(rows)
    n = len(rows)
    worst = max(np.max(np.abs(trace[:, i] - reference[name][:n])) for i, name in enumerate(COMPARED_REALS))
    MEASURED["libcosim vs Rust API, max |difference| (torques, distance, force)"] = float(worst)
    assert np.max(reference["force"][:n]) > 0
    assert worst <= 1e-12
    # fmpy's row k + 1 (at t_{k+1}) is the same sample.
    vs_fmpy = max(
        np.max(np.abs(trace[:, i] - fmpy_trace[name][1 : n + 1])) for i, name in enumerate(COMPARED_REALS)
    )
    MEASURED["libcosim vs fmpy, max |difference|"] = float(vs_fmpy)
    assert vs_fmpy <= 1e-12
