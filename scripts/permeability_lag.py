#!/usr/bin/env python3
"""How fast the coupled mixture lets water through, against Darcy's k.

    .venv/bin/python scripts/permeability_lag.py [--spacing 0.05] [--ratios 1.2,1.3,1.4,1.5]

Oedometer: runs `target/release/mudline run` on examples/scenes/oedometer.toml
with only simulation.smoothing_ratio (h / Δd) changed, and at each of the
benchmark's times Tv = 0.403, 0.848 finds the factor f on cv for which the
Terzaghi–Biot solution (the scene's E, ν, n, k, cf and load table, Duhamel
superposition) fits the ten probes best: f < 1 means the column consolidates
slower than k allows. U-tube: fits δZ = A exp(−s t) + C to the level
difference of each run under docs/verification/utube (the `mudline verify`
runs) over 5–200 s and gives s / (2k/L). Prints two markdown tables.
"""

import argparse
import math
import pathlib
import re
import subprocess
import tempfile
import tomllib

import numpy as np

from spudcan_report import read_series

ROOT = pathlib.Path(__file__).resolve().parents[1]
MUDLINE = ROOT / "target" / "release" / "mudline"
SCENE = ROOT / "examples" / "scenes" / "oedometer.toml"


class Terzaghi:
    """1-D consolidation with Biot storage, drained at the top, under the scene's load table."""

    def __init__(self, scene):
        so, wa = scene["soil"], scene["water"]
        e, nu, n = so["youngs_modulus_pa"], so["poisson_ratio"], so["porosity"]
        m = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
        kf = wa["density_kg_m3"] * wa["sound_speed_m_s"] ** 2
        gamma_w = wa["density_kg_m3"] * scene["simulation"]["gravity_m_s2"]
        self.cv = so["permeability_m_s"] / (gamma_w * (1 / m + n / kf))
        self.b = 1 / (1 + n * m / kf)
        (z0, z1) = so["regions"][0]["z_m"]
        self.height = z1 - z0
        self.top = z1
        xs = so["regions"][0]["x_m"]
        table = np.array(scene["bodies"][0]["motion"]["table"])
        load_t, load_q = table[:, 0], table[:, 1] / (xs[1] - xs[0])
        self.q = load_q[-1]
        # the load history as 200 steps at their mid-times (Duhamel)
        ts = np.linspace(load_t[0], load_t[-1], 201)
        self.dq = np.diff(np.interp(ts, load_t, load_q))
        self.tm = 0.5 * (ts[1:] + ts[:-1])

    def step(self, z, t, cv):
        if t <= 0:
            return 0.0
        zt = (self.top - z) / self.height
        tv = cv * t / self.height**2
        a = (2 * np.arange(200) + 1) * math.pi / 2
        return self.b * float(np.sum(2 / a * np.sin(a * zt) * np.exp(-a * a * tv)))

    def u(self, z, t, cv):
        return sum(d * self.step(z, t - s, cv) for d, s in zip(self.dq, self.tm))


def cv_factor(ref, series, tv):
    """(f, RMS/q at f = 1, RMS/q at the best f) at the row nearest Tv."""
    probes = [(series[h], float(m.group(1)) / 100) for h in series if (m := re.fullmatch(r"excess_pore_pressure_z(\d+)", h))]
    i = int(np.argmin(abs(series["time"] - tv * ref.height**2 / ref.cv)))
    t = series["time"][i]

    def rms(f):
        e = [(u[i] - ref.u(z, t, f * ref.cv)) / ref.q for u, z in probes]
        return math.sqrt(sum(x * x for x in e) / len(e))

    grid = np.arange(0.85, 1.15001, 0.005)
    errs = [rms(f) for f in grid]
    k = int(np.argmin(errs))
    return grid[k], rms(1.0), errs[k]


def oedometer(spacing, ratios):
    text = SCENE.read_text()
    ref = Terzaghi(tomllib.loads(text))
    print(f"Oedometer at Δd = {spacing} m (cv = {ref.cv:.4f} m²/s): the factor on cv that fits best, and the RMS/q without and with it.\n")
    print("| h/Δd | f at Tv 0.403 | RMS 0.403 (f = 1 → f) | f at Tv 0.848 | RMS 0.848 (f = 1 → f) | wall [s] |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for r in ratios:
            scene = pathlib.Path(tmp) / f"oedometer_h{r}.toml"
            scene.write_text(re.sub(r"(?m)^smoothing_ratio = \S+", f"smoothing_ratio = {r}", text))
            out = pathlib.Path(tmp) / f"h{r}"
            log = subprocess.run([str(MUDLINE), "run", str(scene), "--spacing", str(spacing), "--no-snapshots", "--out", str(out)], check=True, capture_output=True, text=True)
            wall = re.search(r"([\d.]+) s wall", log.stdout + log.stderr)
            series = read_series(out / "series.csv")
            cells = []
            for tv in (0.403, 0.848):
                f, e1, ef = cv_factor(ref, series, tv)
                cells += [f"{f:.3f}", f"{e1:.4f} → {ef:.4f}"]
            print(f"| {r} | " + " | ".join(cells) + f" | {wall.group(1) if wall else '?'} |")


def utube(root):
    scene = tomllib.loads((ROOT / "examples" / "scenes" / "utube.toml").read_text())
    (x0, x1) = scene["soil"]["regions"][0]["x_m"]
    rate = 2 * scene["soil"]["permeability_m_s"] / (x1 - x0)
    print(f"\nU-tube (`mudline verify` runs in {root.relative_to(ROOT)}): δZ = A exp(−s t) + C fitted over 5–200 s, against 2k/L = {rate:g} 1/s.\n")
    print("| Δd [m] | s [1/s] | s / (2k/L) | C [m] |")
    print("|---|---|---|---|")
    for run in sorted(root.glob("dd_*"), key=lambda p: -float(p.name[3:])):
        series = read_series(run / "series.csv")
        t, dz = series["time"], series["level_difference"]
        m = t >= 5.0
        best = None
        for c in np.arange(-0.1, 0.1, 0.0005):
            y = dz[m] - c
            if (y <= 0).any():
                continue
            p = np.polyfit(t[m], np.log(y), 1)
            res = float(np.sum((np.exp(np.polyval(p, t[m])) + c - dz[m]) ** 2))
            if best is None or res < best[0]:
                best = (res, c, -p[0])
        print(f"| {run.name[3:]} | {best[2]:.5f} | {best[2] / rate:.3f} | {best[1]:+.4f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, default=0.05)
    ap.add_argument("--ratios", default="1.2,1.3,1.4,1.5")
    ap.add_argument("--utube", type=pathlib.Path, default=ROOT / "docs" / "verification" / "utube")
    args = ap.parse_args()
    oedometer(args.spacing, [float(r) for r in args.ratios.split(",")])
    utube(args.utube.resolve())


if __name__ == "__main__":
    main()
