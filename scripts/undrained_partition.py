#!/usr/bin/env python3
"""How a spudcan run's clay shares the mean total stress below the base between
its pore water and its skeleton (docs/spudcan.md, the clay's pore pressure).

    python scripts/undrained_partition.py --scene examples/scenes/spudcan_clay.toml \\
        --run out/clay_0.35 [--run out/clay_0.5 ...] [--at 0.4 --at 0.8]

For every soil particle (matched by `id` to the first snapshot) in three boxes
below the tip it takes the changes since t = 0 of the excess pore pressure Δu
(the water interpolated at the soil particle), of the mean effective stress
Δp' and so of the mean total stress Δσ = Δp' + Δu. A mixture whose phases
share one volumetric strain ε_v (undrained: no time to drain, k = 2e-7 m/s)
has Δp' = K ε_v and Δu = (K_f / n) ε_v, so Δu = B Δσ with B = 1 / (1 + n K / K_f)
(K the skeleton's bulk modulus at the particle's initial depth, K_f = ρ0 c_f²).
The table prints both, and each phase's own volumetric strain in the box: the
skeleton's from its apparent density (1 − n) ρ_s, the pore water's from its
apparent density n ρ̃ (water particles in the same box, by id), and how far the
skeleton has moved down past its pore water there (the box means of each
phase's vertical displacement since t = 0; Darcy allows ~1e-5 m), and the median
stretch e of the skeleton's lattice there (F fitted by least squares to each soil
particle's neighbours within 2.4 Δd, matched by id to t = 0; e = (λ1/λ2)^¼ − 1 of
FᵀF, the e of F = diag(1 + e, 1/(1 + e))). Prints Markdown.
"""

import argparse
import pathlib
import sys
import tomllib

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from spudcan_report import read_series, read_vtu, snapshots  # noqa: E402


def fields(path):
    raw = read_vtu(path)
    pts = raw.pop("points")
    d = {k: (v[:, 0] if v.ndim == 2 and v.shape[1] == 1 else v) for k, v in raw.items()}
    d["r"], d["z"] = pts[:, 0], pts[:, 2]
    return d


def lattice_stretch(x0, x, sel, reach):
    """Median stretch e of the deformation gradient fitted around each selected particle."""
    out = []
    for a in np.where(sel)[0]:
        nb = np.hypot(*(x0 - x0[a]).T) < reach
        nb[a] = False
        if nb.sum() < 6:
            continue
        f = np.linalg.lstsq(x0[nb] - x0[a], x[nb] - x[a], rcond=None)[0].T
        lam = np.linalg.eigvalsh(f.T @ f)
        out.append((lam[1] / lam[0]) ** 0.25 - 1.0)
    return float(np.median(out)) if out else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", required=True)
    ap.add_argument("--run", action="append", required=True)
    ap.add_argument("--at", action="append", type=float, help="d/D (default 0.4 and 0.8)")
    args = ap.parse_args()
    scene = tomllib.loads(pathlib.Path(args.scene).read_text())
    soil, water, shape = scene["soil"], scene["water"], scene["bodies"][0]["shape"]
    diameter = shape["diameter_m"]
    mudline = max(r["z_m"][1] for r in soil["regions"])
    n0, nu = soil["porosity"], soil["poisson_ratio"]
    e0, ke = soil["youngs_modulus_pa"], soil.get("youngs_modulus_gradient_pa_m", 0.0)
    kf = water["density_kg_m3"] * water["sound_speed_m_s"] ** 2
    spacing = scene["simulation"]["spacing_m"]
    boxes = [("r < D/4, 0–0.1 D below the tip", 0.25, 0.0, 0.1),
             ("r < D/4, 0.1–0.25 D below the tip", 0.25, 0.1, 0.25),
             ("r < D/2, 0–0.25 D below the tip", 0.5, 0.0, 0.25)]
    print("| run | d/D | box | soil particles | Δu [kPa] | Δp' [kPa] | Δσ = Δp' + Δu [kPa] | Δu/Δσ | B | B Δσ [kPa] "
          "| ε_v skeleton | ε_v pore water | skeleton's descent past its water [m] | lattice stretch e |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for run in map(pathlib.Path, args.run):
        # the run's spacing: --spacing overrides the scene's, so take it from the lattice
        zs = np.unique(np.round(fields(snapshots(run, "soil")[0][1])["z"], 6))
        dd = float(np.median(np.diff(zs))) if len(zs) > 1 else spacing
        soil_snaps, water_snaps = snapshots(run, "soil"), snapshots(run, "water")
        s0, w0 = fields(soil_snaps[0][1]), fields(water_snaps[0][1])
        s_index = {int(i): k for k, i in enumerate(s0["id"])}
        w_index = {int(i): k for k, i in enumerate(w0["id"])}
        series = read_series(run / "series.csv")
        time, d_over_d = series["time"], series["penetration_over_diameter"]
        for target in args.at or [0.4, 0.8]:
            if d_over_d.max() < target:
                continue
            t = float(np.interp(target, d_over_d, time))
            k = int(np.argmin([abs(ts - t) for ts, _ in soil_snaps]))
            ts = soil_snaps[k][0]
            s, w = fields(soil_snaps[k][1]), fields(water_snaps[k][1])
            # the tip's elevation at the snapshot (the series' tip depth there)
            tip = mudline - float(np.interp(ts, time, series["tip_depth"]))
            dd_at = float(np.interp(ts, time, d_over_d))
            j0 = np.array([s_index[int(i)] for i in s["id"]])
            a0 = np.array([w_index[int(i)] for i in w["id"]])
            bulk = (e0 + ke * (mudline - s0["z"][j0])) / (3.0 * (1.0 - 2.0 * nu))
            du = s["excess_pore_pressure_Pa"] - s0["excess_pore_pressure_Pa"][j0]
            dpe = s["p_eff_Pa"] - s0["p_eff_Pa"][j0]
            ev_s = s["apparent_density_kg_m3"] / s0["apparent_density_kg_m3"][j0] - 1.0
            ev_w = w["apparent_density_kg_m3"] / w0["apparent_density_kg_m3"][a0] - 1.0
            dz_s, dz_w = s["z"] - s0["z"][j0], w["z"] - w0["z"][a0]
            x0, x = np.c_[s0["r"][j0], s0["z"][j0]], np.c_[s["r"], s["z"]]
            for label, rmax, top, bottom in boxes:
                def inside(d):
                    return (d["r"] < rmax * diameter) & (d["z"] < tip - top * diameter) & (d["z"] > tip - bottom * diameter)
                sel, wsel = inside(s), inside(w)
                if sel.sum() == 0:
                    continue
                b = 1.0 / (1.0 + n0 * bulk[sel] / kf)
                total = dpe[sel].mean() + du[sel].mean()
                print(f"| {run.name} | {dd_at:.2f} (t = {ts:.0f} s) | {label} | {sel.sum()} | {du[sel].mean() / 1e3:.0f} "
                      f"| {dpe[sel].mean() / 1e3:.0f} | {total / 1e3:.0f} | {du[sel].mean() / total:.2f} | {b.mean():.2f} "
                      f"| {b.mean() * total / 1e3:.0f} | {ev_s[sel].mean() * 100:+.2f} % | {ev_w[wsel].mean() * 100:+.2f} % "
                      f"| {dz_w[wsel].mean() - dz_s[sel].mean():.3f} | {lattice_stretch(x0, x, sel, 2.4 * dd):.3f} |")


if __name__ == "__main__":
    main()
