"""The `.vtu` snapshots of `mudline run` as meshio (and so ParaView's reader
family) sees them: one vertex cell per particle, the documented fields, and
values consistent with the run (src/output/vtk.rs)."""

import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import meshio  # scripts/python-env installs it
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def mudline() -> pathlib.Path:
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    exe = target / "release" / "mudline"
    if not exe.is_file():
        pytest.fail(f"{exe} does not exist: build it with `cargo build --release`")
    return exe


def test_meshio_reads_the_water_and_soil_snapshots(tmp_path):
    # the U-tube at its coarsest spacing: water and soil, two snapshots (t = 0 and the end)
    subprocess.run([str(mudline()), "run", str(ROOT / "examples/scenes/utube.toml"), "--spacing", "0.2",
                    "--end-time", "0.01", "--out", str(tmp_path)], check=True, capture_output=True)
    pvd = ET.parse(tmp_path / "soil.pvd").getroot()
    times = [float(d.get("timestep")) for d in pvd.iter("DataSet")]
    assert times[0] == 0.0 and times[-1] == pytest.approx(0.01)

    soil = meshio.read(tmp_path / "soil_00000.vtu")
    n = len(soil.points)
    assert n == 25, "5 × 5 soil particles in the block at Δd 0.2 m"
    assert soil.points.shape == (n, 3) and np.all(soil.points[:, 1] == 0.0), "points are (x, 0, z)"
    assert [(c.type, len(c.data)) for c in soil.cells] == [("vertex", n)]
    assert np.array_equal(soil.cells[0].data.ravel(), np.arange(n))
    for field in ["id", "pressure_Pa", "excess_pore_pressure_Pa", "porosity", "apparent_density_kg_m3",
                  "sigma_eff_xx_Pa", "sigma_eff_zz_Pa", "sigma_eff_xz_Pa", "sigma_eff_yy_Pa", "p_eff_Pa", "q_Pa",
                  "plastic_strain"]:
        assert soil.point_data[field].shape == (n,), field
    assert soil.point_data["velocity_m_s"].shape == (n, 3)
    assert soil.point_data["id"].dtype == np.uint32
    assert len(set(soil.point_data["id"])) == n
    assert np.all((soil.point_data["porosity"] > 0.0) & (soil.point_data["porosity"] < 1.0))
    assert np.all(soil.point_data["sigma_eff_zz_Pa"] <= 0.0), "geostatic start: compression (tension positive)"

    water = meshio.read(tmp_path / "water_00001.vtu")
    m = len(water.points)
    assert m > n and [(c.type, len(c.data)) for c in water.cells] == [("vertex", m)]
    # the still-water pressure the excess is taken against grows downwards; ρ̃ = ρ / n
    still = water.point_data["pressure_Pa"] - water.point_data["excess_pore_pressure_Pa"]
    order = np.argsort(water.points[:, 2], kind="stable")
    assert np.all(np.diff(still[order]) <= 1e-6 * still.max()) and still[order[0]] > still[order[-1]]
    rho_n = water.point_data["apparent_density_kg_m3"] / water.point_data["porosity"]
    assert np.allclose(water.point_data["intrinsic_density_kg_m3"], rho_n, rtol=1e-12)
