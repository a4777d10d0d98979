"""Spudcan.fmu in FMPy (FMI 2.0 Co-Simulation): validation, velocity and load
control through simulate_fmu with structured input arrays, wrong call order,
bad parameters, and get/set/serialize FMU state through FMU2Slave.

Coarse spacing (0.4 m) and short horizons keep each test to seconds.
"""

from ctypes import byref

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
)
from fmpy.validation import validate_fmu

SPACING = 0.4  # m: coarse, for CI
OUTPUTS = [
    "penetration",
    "penetration_over_diameter",
    "tip_depth",
    "resistance_force",
    "resistance",
    "resistance_force_now",
    "resistance_now",
    "pore_pressure_base",
    "excess_pore_pressure_base",
    "max_excess_pore_pressure",
    "spudcan_velocity",
    "stable_time_step",
    "particle_count",
    "particles_left_domain",
]


def assert_finite(result):
    for name in OUTPUTS:
        v = np.asarray(result[name], dtype=float)
        assert np.all(np.isfinite(v)), f"{name} has non-finite values: {v}"


class Slave:
    """FMU2Slave with a logger that keeps the FMU's messages."""

    def __init__(self, fmu, unzipped, name="test"):
        self.md = read_model_description(fmu)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def log(env, instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._log = fmi2CallbackLoggerTYPE(log)  # keep the callback alive
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._log
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        try:  # FMPy's proxy formats printf-style messages, as for its default logger
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(self.callbacks))
        except Exception:
            pass
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=unzipped,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.callbacks)
        self.time = 0.0

    def logged(self, text):
        return any(text in m for _, _, m in self.messages)

    def init(self, **reals):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setReal([self.vr["spacing"]], [SPACING])
        for k, v in reals.items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def outputs(self):
        names = [n for n in OUTPUTS if n not in ("particle_count", "particles_left_domain")]
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def run(self, n, h):
        rows = []
        for _ in range(n):
            self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
            self.time += h
            rows.append(self.outputs())
        return np.array(rows)

    def close(self):
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()


def test_validate_fmu_reports_nothing(fmu):
    assert validate_fmu(fmu) == []


def test_model_description_declares_state_capabilities(fmu):
    md = read_model_description(fmu)
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    units = {u.name for u in md.unitDefinitions}
    assert {"m", "m/s", "N", "Pa", "kg", "deg", "kg/m3", "s"} <= units
    # start values are the packaged sand scene's own
    import tomllib

    from conftest import ROOT

    scene = tomllib.loads((ROOT / "examples" / "scenes" / "spudcan_sand.toml").read_text())
    start = {v.name: v.start for v in md.modelVariables}
    assert "scene" not in start, "each FMU runs its own scene"
    assert float(start["spacing"]) == scene["simulation"]["spacing_m"]
    assert float(start["friction_angle"]) == scene["soil"]["friction_angle_deg"]
    assert float(start["permeability"]) == scene["soil"]["permeability_m_s"]
    assert float(start["diameter"]) == scene["bodies"][0]["shape"]["diameter_m"]
    assert float(start["interface_friction"]) == scene["bodies"][0]["soil_friction"]


def test_velocity_control_penetration_follows_input(fmu):
    # a ramp from 0.5 to 1.5 m/s over 0.2 s (FMPy samples it at each communication point)
    signal = np.array(
        [(0.0, 0.5, 0.0), (0.2, 1.5, 0.0)],
        dtype=[("time", np.float64), ("velocity", np.float64), ("load", np.float64)],
    )
    h = 0.01
    r = simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=0.2,
        output_interval=h,
        start_values={"spacing": SPACING},
        input=signal,
        output=OUTPUTS,
    )
    assert_finite(r)
    t = r["time"]
    applied = np.interp(t[:-1], signal["time"], signal["velocity"])  # input held over [t_k, t_k+1]
    np.testing.assert_allclose(r["spudcan_velocity"][1:], applied, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.diff(r["tip_depth"]), applied * np.diff(t), rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(np.diff(r["penetration"]), applied * np.diff(t), rtol=1e-7, atol=1e-12)
    # held inputs: the travel is the left Riemann sum of the ramp (0.195 m for 20 steps)
    assert r["tip_depth"][-1] - r["tip_depth"][0] == pytest.approx(0.195, rel=1e-9)


def test_velocity_control_resistance_rises_with_depth(fmu):
    # 2 m/s from 0.4 m above the mudline (at 0.4 m spacing) to about 0.6 m tip depth
    r = simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=0.5,
        output_interval=0.02,
        start_values={"spacing": SPACING, "velocity": 2.0},
        output=OUTPUTS,
    )
    assert_finite(r)
    depth, force = r["tip_depth"], r["resistance_force"]
    assert depth[-1] > 0.5
    shallow = force[(depth > 0.0) & (depth <= 0.2)]
    deep = force[depth > 0.4]
    assert len(shallow) >= 3 and len(deep) >= 3
    assert deep.mean() > shallow.mean() > 0.0, (shallow, deep)
    # resistance is the force over the plan area of the 6 m spudcan
    np.testing.assert_allclose(r["resistance"], force / (np.pi * 6.0**2 / 4), rtol=1e-12)


def test_load_control_larger_load_penetrates_deeper(fmu):
    finals = []
    for load in (1.0e6, 4.0e6):
        # a small load, then a step at t = 0.055 s (off the output grid: FMPy shortens the step to it), held
        signal = np.array(
            [(0.0, 0.0, 0.1 * load), (0.055, 0.0, 0.1 * load), (0.055, 0.0, load), (0.3, 0.0, load)],
            dtype=[("time", np.float64), ("velocity", np.float64), ("load", np.float64)],
        )
        r = simulate_fmu(
            fmu,
            start_time=0.0,
            stop_time=0.3,
            output_interval=0.01,
            start_values={"spacing": SPACING, "load_control": True},
            input=signal,
            output=OUTPUTS,
        )
        assert_finite(r)
        assert np.any(np.isclose(r["time"], 0.055)), "a communication point at the load step"
        v = r["spudcan_velocity"]
        assert np.all(np.abs(v) <= 1.0 + 1e-12), "speed limit of load control"
        assert r["tip_depth"][-1] > r["tip_depth"][0], "a downward load moves the spudcan down"
        finals.append(r["tip_depth"][-1] - r["tip_depth"][0])
    assert finals[1] > finals[0], finals


def test_variable_communication_step_sizes(fmu, unzipped):
    s = Slave(fmu, unzipped, "variable-steps")
    s.init(velocity=1.0)
    tip0 = s.fmu.getReal([s.vr["tip_depth"]])[0]
    steps = [0.01, 0.003, 0.017, 0.0005, 0.0095, 0.01]
    for h in steps:
        s.fmu.doStep(currentCommunicationPoint=s.time, communicationStepSize=h)
        s.time += h
        tip = s.fmu.getReal([s.vr["tip_depth"]])[0]
        assert tip - tip0 == pytest.approx(1.0 * s.time, rel=1e-9)
    assert s.fmu.getRealStatus(2) == pytest.approx(sum(steps), rel=1e-12)  # fmi2LastSuccessfulTime
    s.close()


def test_wrong_call_order_is_an_error_with_a_message(fmu, unzipped):
    s = Slave(fmu, unzipped, "order")
    with pytest.raises(FMICallException) as e:
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert e.value.status == fmi2Error
    assert s.logged("fmi2DoStep: illegal call sequence"), s.messages
    s.fmu.reset()
    s.init()
    s.close()


def test_negative_spacing_is_an_error_with_a_message(fmu, unzipped):
    s = Slave(fmu, unzipped, "spacing")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.setReal([s.vr["spacing"]], [-0.4])
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        s.fmu.exitInitializationMode()
    assert e.value.status == fmi2Error
    assert s.logged("spacing (scene key simulation.spacing_m) = -0.4: must be > 0"), s.messages
    s.fmu.freeInstance()


def _start_values(fmu):
    """Every start value of the model description, as a master that writes them all would."""
    md = read_model_description(fmu)
    out = {}
    for v in md.modelVariables:
        if v.causality in ("parameter", "input") and v.start is not None:
            out[v.name] = {"Boolean": lambda x: x in ("true", "1"), "String": str}.get(v.type, float)(v.start)
    return out


@pytest.mark.parametrize("which", ["fmu", "clay_fmu"])
def test_every_start_value_written_gives_the_scenes_own_run(which, request):
    # issue 22, item 7: the start values are the FMU's own scene's, so a master
    # that writes them all runs that scene unchanged (with a `scene` parameter,
    # writing the sand's start values ran the clay with sand's soil: 1.02 MN
    # against 2.42 MN after 1 s)
    import tomllib

    from conftest import ROOT

    fmu = request.getfixturevalue(which)
    starts = _start_values(fmu)
    scene = tomllib.loads((ROOT / "examples" / "scenes" / ("spudcan_sand.toml" if which == "fmu" else "spudcan_clay.toml")).read_text())
    assert starts["diameter"] == scene["bodies"][0]["shape"]["diameter_m"]
    assert starts["friction_angle"] == scene["soil"]["friction_angle_deg"]
    assert starts["velocity"] == -scene["bodies"][0]["motion"]["table"][0][2]
    assert starts["drainage"] == scene["soil"]["drainage"]
    coarse = {"spacing": 1.0}
    kw = dict(stop_time=1.0, output_interval=0.1, output=["resistance_force", "penetration_over_diameter"])
    alone = simulate_fmu(fmu, start_values=coarse, **kw)
    written = simulate_fmu(fmu, start_values={**starts, **coarse}, **kw)
    assert np.array_equal(alone["resistance_force"], written["resistance_force"])
    assert np.array_equal(alone["penetration_over_diameter"], written["penetration_over_diameter"])
    assert alone["resistance_force"][-1] > 0.0


def test_main_job_clay_reaches_the_target_d_over_d(clay_fmu, tmp_path):  # clay_fmu: built
    # issue 22, item 7: `--scene clay --to 0.8` divided by the sand's 6 m and ran
    # at the sand's 0.2 m/s, stopping at a labelled 0.82 that was d/D 0.39
    import csv
    import subprocess
    import sys

    from conftest import ROOT

    out = tmp_path / "clay"
    subprocess.run(
        [sys.executable, str(ROOT / "examples" / "spudcan_penetration.py"), "--scene", "clay", "--to", "0.8",
         "--spacing", "1.0", "--step", "0.5", "--out", str(out)],
        check=True,
    )
    rows = list(csv.DictReader(open(out / "penetration.csv")))
    dd = [float(r["penetration_over_diameter [-]"]) for r in rows]
    pen = [float(r["penetration [m]"]) for r in rows]
    t = [float(r["time [s]"]) for r in rows]
    assert dd[-1] >= 0.8 and dd[-2] < 0.8, dd[-3:]
    np.testing.assert_allclose(np.array(pen) / 12.5, dd, rtol=1e-12, atol=1e-12)
    # the clay scene's own speed, 0.5 m/s
    assert (pen[-1] - pen[0]) / (t[-1] - t[0]) == pytest.approx(0.5, rel=1e-9)


def test_jackup_preload_holds_the_full_preload(fmu, tmp_path):  # fmu: built
    # issue 21, item 5: the drained sand carries the held preload; settlement over
    # the second half of the hold < 0.5 % of D
    import re
    import subprocess
    import sys

    from conftest import ROOT

    p = subprocess.run([sys.executable, str(ROOT / "examples" / "jackup_preload.py"), "--short", "--out", str(tmp_path)],
                       check=True, capture_output=True, text=True)
    m = re.search(r"settlement ([-+][\d.]+) m \(([-+][\d.]+) % of D", p.stdout)
    assert m, p.stdout
    assert abs(float(m.group(2))) < 0.5, p.stdout


def test_get_set_state_rollback_reproduces_outputs_exactly(fmu, unzipped):
    s = Slave(fmu, unzipped, "rollback")
    s.init()
    h = 0.02
    s.run(2, h)
    state = s.fmu.getFMUstate()
    t_saved = s.time
    at_saved = s.outputs()
    first = s.run(3, h)
    assert not np.array_equal(first[-1], at_saved)

    s.fmu.setFMUstate(state)
    s.time = t_saved
    assert np.array_equal(s.outputs(), at_saved), "outputs right after setFMUstate"
    again = s.run(3, h)
    assert np.array_equal(again, first)

    # through bytes
    data = s.fmu.serializeFMUstate(state)
    s.fmu.freeFMUstate(state)
    restored = s.fmu.deSerializeFMUstate(data)
    s.fmu.setFMUstate(restored)
    s.time = t_saved
    third = s.run(3, h)
    assert np.array_equal(third, first)
    assert s.fmu.serializeFMUstate(restored) == data
    s.fmu.freeFMUstate(restored)
    s.close()


def test_parameters_written_again_after_initialisation_are_a_warning(fmu, unzipped):
    # issue 22, item 8: a master that writes every parameter again after
    # initialisation, with the values they have, is warned, not stopped
    s = Slave(fmu, unzipped, "rewrite")
    s.init()
    s.run(1, 0.02)
    params = [v for v in s.md.modelVariables if v.causality == "parameter" and v.type == "Real"]
    values = s.fmu.getReal([v.valueReference for v in params])
    s.fmu.setReal([v.valueReference for v in params], values)  # fmi2Warning: FMPy does not raise
    assert s.logged("set after initialisation to the value it has"), s.messages
    s.run(1, 0.02)
    with pytest.raises(FMICallException) as e:
        s.fmu.setReal([s.vr["friction_angle"]], [values[[v.name for v in params].index("friction_angle")] + 1.0])
    assert e.value.status == fmi2Error
    s.fmu.freeInstance()


def test_an_unknown_log_category_is_a_warning(fmu, unzipped):
    s = Slave(fmu, unzipped, "categories")
    s.fmu.setDebugLogging(True, ["logEvents", "logNoSuchThing"])
    assert s.logged('"logNoSuchThing" is not a log category of this FMU'), s.messages
    s.init()
    s.run(1, 0.02)
    s.close()
