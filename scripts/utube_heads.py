#!/usr/bin/env python3
"""Where the U-tube's head is lost, from a `mudline run examples/scenes/utube.toml` folder
(docs/verification.md, the U-tube's stall).

    python scripts/utube_heads.py out/utube_0.1

For each water snapshot: the arms' surface levels (top particle in each arm), the
piezometric head z + p̃ / (ρ0 g) of the water in the channel (0.15 < z < 0.85 m)
in 0.25 m bins along x, and the number of water particles in the soil block
(1.5 < x < 2.5 m, z < 1 m) with the mean apparent density of those in its core.
Darcy's flux follows the head difference across the block's faces (x = 1.5 and
2.5 m), not the level difference. Prints Markdown.
"""

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from spudcan_report import read_vtu, snapshots  # noqa: E402

RHO0, G = 1000.0, 9.81
BINS = np.arange(0.0, 4.01, 0.25)


def main():
    run = pathlib.Path(sys.argv[1])
    centres = 0.5 * (BINS[:-1] + BINS[1:])
    print("| t [s] | level left / right [m] | level difference [m] | water particles in the block | core apparent density [kg/m³] | "
          + " | ".join(f"head at x = {c:.2f}" for c in centres) + " |")
    print("| --- " * (5 + len(centres)) + "|")
    for t, path in snapshots(run, "water"):
        d = read_vtu(path)
        x, z = d["points"][:, 0], d["points"][:, 2]
        p = d["pressure_Pa"]
        rho = d["apparent_density_kg_m3"]
        head = z + p / (RHO0 * G)
        channel = (z > 0.15) & (z < 0.85)
        heads = [head[channel & (x >= a) & (x < b)].mean() for a, b in zip(BINS[:-1], BINS[1:])]
        left, right = z[x < 1.0].max(), z[x > 3.0].max()
        block = (x > 1.5) & (x < 2.5) & (z < 1.0)
        core = (x > 1.7) & (x < 2.3) & (z > 0.2) & (z < 0.8)
        print(f"| {t:.0f} | {left:.3f} / {right:.3f} | {left - right:.3f} | {block.sum()} | {rho[core].mean():.1f} | "
              + " | ".join(f"{h:.2f}" for h in heads) + " |")


if __name__ == "__main__":
    main()
