"""The parameter sweep example (examples/probabilistic_penetration.py): a
4-sample sweep of Spudcan.fmu at Δd = 1.0 m on a two-worker LocalCluster,
its quantiles against numpy's percentiles of the curves it writes, the
samples' reproducibility from the seed, and errors for bad sweep files."""

import csv
import os
import pathlib
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples"))
import probabilistic_penetration as pp  # noqa: E402

SWEEP = """
fmu = "{fmu}"
spacing_m = 1.0
velocity_m_s = 0.5
to = 0.1
samples = 4
seed = 7
grid_step = 0.01
step_s = 0.2

[parameters.friction_angle]
distribution = "normal"
mean = 31.5
sd = 2.0
min = 27.0
max = 36.0

[parameters.youngs_modulus]
distribution = "lognormal"
mean = 30.0e6
sd = 7.5e6

[parameters.interface_friction]
distribution = "uniform"
min = 0.2
max = 0.4
"""


def write_sweep(path, fmu, text=SWEEP):
    # the sweep file resolves a relative FMU path against its own folder
    fmu = fmu if fmu in pp.FMUS else pathlib.Path(fmu).resolve().as_posix()
    path.write_text(text.format(fmu=fmu))
    return path


@pytest.fixture(scope="module")
def swept(fmu, tmp_path_factory):
    from distributed import Client, LocalCluster

    tmp = tmp_path_factory.mktemp("sweep")
    file = write_sweep(tmp / "sweep.toml", fmu)
    # the workers' scratch folders (and the FMU each unpacks there) under the test's own
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      local_directory=str(tmp / "dask")) as cluster, \
            Client(cluster) as client:
        s, samples, results, grid, q, wall = pp.sweep(file, tmp / "out", client, progress=False)
    return {"file": file, "out": tmp / "out", "sweep": s, "samples": samples, "results": results, "grid": grid}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_four_runs_finish_on_the_workers_with_one_solver_thread_each(swept):
    rows = read(swept["out"] / "samples.csv")
    assert [r["status"] for r in rows] == ["ok"] * 4, [r["message"] for r in rows]
    assert [int(r["solver_threads"]) for r in rows] == [1] * 4
    assert all(float(r["final_penetration_over_diameter"]) >= 0.1 for r in rows)
    # run in the workers' processes, not the test's
    assert os.getpid() not in {r["pid"] for r in swept["results"]}


def test_quantiles_are_ordered_and_are_numpys_percentiles_of_the_written_curves(swept):
    q = read(swept["out"] / "quantiles.csv")
    assert list(q[0]) == ["penetration_over_diameter", "runs", "resistance_p10_pa", "resistance_p50_pa",
                          "resistance_p90_pa", "excess_pore_pressure_p10_pa", "excess_pore_pressure_p50_pa",
                          "excess_pore_pressure_p90_pa"]
    grid = np.array([float(r["penetration_over_diameter"]) for r in q])
    assert grid[-1] == pytest.approx(0.1) and len(grid) >= 10
    assert {int(r["runs"]) for r in q} == {4}
    curves = read(swept["out"] / "curves.csv")
    assert list(curves[0]) == ["sample", "penetration_over_diameter", "resistance_pa", "excess_pore_pressure_pa"]
    assert sorted({int(r["sample"]) for r in curves}) == [0, 1, 2, 3]
    for name, col in (("resistance", "resistance_pa"), ("excess_pore_pressure", "excess_pore_pressure_pa")):
        per_run = np.array([[float(r[col]) for r in curves if int(r["sample"]) == i] for i in range(4)])
        assert per_run.shape == (4, len(grid))
        p = np.array([[float(r[f"{name}_p{k}_pa"]) for r in q] for k in (10, 50, 90)])
        assert np.all(p[0] <= p[1]) and np.all(p[1] <= p[2]), name
        np.testing.assert_array_equal(p, np.percentile(per_run, [10, 50, 90], axis=0))
    # the runs differ: the band has width where the sand carries load
    res = np.array([[float(r[f"resistance_p{k}_pa"]) for r in q] for k in (10, 90)])
    assert np.max(res[1] - res[0]) > 0.0


def test_the_plot_is_written(swept):
    png = swept["out"] / "quantiles.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_the_same_seed_draws_the_same_samples(swept):
    again = pp.draw_samples(pp.load_sweep(swept["file"]))
    assert again == swept["samples"]
    rows = read(swept["out"] / "samples.csv")
    for r, s in zip(rows, again):
        assert {k: float(r[k]) for k in s} == s
    other = dict(pp.load_sweep(swept["file"]), seed=8)
    assert pp.draw_samples(other) != again
    # the truncation holds
    assert all(27.0 <= s["friction_angle"] <= 36.0 for s in pp.draw_samples(dict(other, samples=2000)))


def test_a_failed_run_is_reported_with_the_fmus_message(fmu):
    # ψ above φ: the FMU refuses the parameters at initialisation
    r = pp.run_sample(0, open(fmu, "rb").read(), {"spacing": 1.0, "friction_angle": 20.0, "dilatancy_angle": 25.0},
                      0.5, 0.1, 0.2)
    assert not r["ok"]
    assert "dilatancy" in r["message"], r["message"]


def test_failed_samples_are_marked_and_left_out_of_the_quantiles(fmu, tmp_path, capsys):
    # ψ = 24° is above φ for the samples drawn below 24°: the FMU refuses those
    text = SWEEP.replace("[parameters.friction_angle]", "[fixed]\ndilatancy_angle = 24.0\n\n[parameters.friction_angle]")
    text = text.replace("mean = 31.5\nsd = 2.0\nmin = 27.0\nmax = 36.0", "mean = 24.0\nsd = 2.0")
    file = write_sweep(tmp_path / "mixed.toml", fmu, text.replace("samples = 4", "samples = 6"))
    s, samples, results, grid, q, wall = pp.sweep(file, tmp_path / "out", client=None, progress=False)
    refused = [s["friction_angle"] < 24.0 for s in samples]
    assert 0 < sum(refused) < len(samples), samples  # the seed gives both kinds
    rows = read(tmp_path / "out" / "samples.csv")
    assert [r["status"] == "failed" for r in rows] == refused
    assert all("dilatancy_angle" in r["message"] for r, bad in zip(rows, refused) if bad)
    kept = sorted({int(r["sample"]) for r in read(tmp_path / "out" / "curves.csv")})
    assert kept == [i for i, bad in enumerate(refused) if not bad]
    assert {int(r["runs"]) for r in read(tmp_path / "out" / "quantiles.csv")} == {len(kept)}
    err = capsys.readouterr().err
    assert all(f"FAILED sample {i} " in err for i, bad in enumerate(refused) if bad), err


def test_an_unknown_distribution_is_an_error_naming_the_key(tmp_path):
    file = write_sweep(tmp_path / "bad.toml", "sand", SWEEP.replace('"lognormal"', '"weibull"'))
    with pytest.raises(pp.SweepError) as e:
        pp.load_sweep(file)
    assert "parameters.youngs_modulus.distribution = 'weibull'" in str(e.value)
    assert "normal, lognormal, uniform" in str(e.value)


def test_a_parameter_the_fmu_lacks_is_an_error_naming_it(fmu, tmp_path):
    from fmpy import read_model_description

    s = pp.load_sweep(write_sweep(tmp_path / "bad.toml", fmu, SWEEP.replace("interface_friction", "wall_friction")))
    with pytest.raises(pp.SweepError, match=r"parameters\.wall_friction: not a Real parameter of Spudcan "
                                            r"\(allowed: .*interface_friction"):
        pp.check_against_model(s, read_model_description(fmu))
