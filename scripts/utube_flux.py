#!/usr/bin/env python3
"""Is the U-tube's level difference moved by seepage? From `mudline run` folders of
examples/scenes/utube.toml with water snapshots (docs/verification.md, the U-tube at Δd 0.05 m).

    python scripts/utube_flux.py out/utube_0.1 out/utube_0.05 [--windows 2-20,20-40]

Per time window (means over the snapshots inside it): the seepage through the block,
n × the mean x-velocity of the pore water in its core (1.6 < x < 2.4, 0.1 < z < 0.9 m);
Darcy's flux k Δh / L for the head z + p̃ / (ρ0 g) across its faces (medians at
0.15 < z < 0.85 m, x = 1.35–1.5 against 2.5–2.65 m); the flux that the level
difference's decay implies, −½ dδZ/dt (arms as wide as the block is high); and how fast
each arm's level moves. k, n and L (the soil region's x-extent) are read from the scene
(--scene, default examples/scenes/utube.toml). Prints Markdown.
"""

import argparse
import pathlib
import sys
import tomllib

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from spudcan_report import read_series, read_vtu, snapshots  # noqa: E402

RHO0, G = 1000.0, 9.81


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=pathlib.Path)
    ap.add_argument("--windows", default="2-20,20-40", help="time windows a-b [s], comma separated")
    ap.add_argument("--scene", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parents[1] / "examples/scenes/utube.toml")
    args = ap.parse_args()
    soil = tomllib.loads(args.scene.read_text())["soil"]
    k, n = soil["permeability_m_s"], soil["porosity"]
    x0, x1 = soil["regions"][0]["x_m"]
    length = x1 - x0
    windows = [tuple(float(v) for v in w.split("-")) for w in args.windows.split(",")]
    print("| run | window [s] | n v in the core [mm/s] | Darcy of the face heads [mm/s] | ratio "
          "| −½ dδZ/dt [mm/s] | left arm falls / right arm rises [mm/s] |")
    print("| --- " * 7 + "|")
    for run in args.runs:
        s = read_series(run / "series.csv")
        t_s = s["time"]
        rows = []
        for t, path in snapshots(run, "water"):
            d = read_vtu(path)
            x, z = d["points"][:, 0], d["points"][:, 2]
            head = z + d["pressure_Pa"] / (RHO0 * G)
            core = (x > 1.6) & (x < 2.4) & (z > 0.1) & (z < 0.9)
            band = (z > 0.15) & (z < 0.85)
            up, down = band & (x > 1.35) & (x < 1.5), band & (x > 2.5) & (x < 2.65)
            rows.append((t, n * d["velocity_m_s"][core, 0].mean(), k * (np.median(head[up]) - np.median(head[down])) / length))
        rows = np.array(rows)
        for a, b in windows:
            inside = (rows[:, 0] >= a) & (rows[:, 0] <= b)
            ia, ib = np.searchsorted(t_s, a), np.searchsorted(t_s, b)
            if ib >= len(t_s) or not inside.any():
                print(f"| {run} | {a:g}–{b:g} | (the run ends at {t_s[-1]:g} s) | | | | |")
                continue
            dt = t_s[ib] - t_s[ia]
            q_core, q_head = rows[inside, 1].mean(), rows[inside, 2].mean()
            q_levels = -0.5 * (s["level_difference"][ib] - s["level_difference"][ia]) / dt
            falls = -(s["level_left"][ib] - s["level_left"][ia]) / dt
            rises = (s["level_right"][ib] - s["level_right"][ia]) / dt
            print(f"| {run} | {a:g}–{b:g} | {1e3 * q_core:.2f} | {1e3 * q_head:.2f} | {q_core / q_head:.2f} "
                  f"| {1e3 * q_levels:.2f} | {1e3 * falls:.2f} / {1e3 * rises:.2f} |")


if __name__ == "__main__":
    main()
