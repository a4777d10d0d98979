#!/usr/bin/env python3
"""Plots and table for docs/spudcan.md from `mudline run` output folders.

    python scripts/spudcan_report.py --case sand:0.5=out/sand_0.5 --case sand:0.25=out/sand_0.25 \\
        --case clay:0.5=out/clay_0.5 ... --out docs/spudcan

Each --case is KIND:SPACING=DIR, DIR holding series.csv, water_*.vtu,
water.pvd and the run's log as DIR.log (the `mudline run` summary line gives
particles, steps and wall time). The ISO 19905-1 curves come from
`mudline iso SCENE` (src/reference/bearing_capacity.rs). Writes
OUT/{sand,clay}_resistance.png, OUT/{sand,clay}_excess_pore_pressure.png,
OUT/KIND_field_DD.png, OUT/KIND_cost.png (each quantity's error against its
reference over the run's wall time), OUT/cost.csv (the same numbers, which
fmu-build puts in each FMU's documentation) and prints a Markdown table.
"""

import argparse
import csv
import pathlib
import re
import subprocess
import tomllib
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENES = {"sand": ROOT / "examples/scenes/spudcan_sand.toml", "clay": ROOT / "examples/scenes/spudcan_clay.toml"}
# Wu et al. (2018): sand resistance ≈ 550 kPa at d/D ≈ 0.3 (Fig. 14); clay maximum excess pore
# pressure below the spudcan ≈ 60 kPa at d/D = 0.4 and ≈ 130 kPa at d/D = 0.8 (Fig. 20).
PAPER = {"sand": [(0.3, 550e3)], "clay": [(0.4, 60e3), (0.8, 130e3)]}


def read_series(path):
    # (the last line, "# end: finished at t = …" or "# end: stopped …", is a comment)
    with open(path) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    head = [h.split(" [")[0] for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {h: data[:, k] for k, h in enumerate(head)}


def read_vtu(path):
    """Points (key "points", n × 3) and point-data arrays of a `.vtu` snapshot, read with meshio."""
    mesh = meshio.read(path)
    return {"points": mesh.points, **mesh.point_data}


def snapshots(run, phase):
    root = ET.parse(run / f"{phase}.pvd").getroot()
    return [(float(d.get("timestep")), run / d.get("file")) for d in root.iter("DataSet")]


def iso(kind, to):
    text = subprocess.run([str(ROOT / "target/release/mudline"), "iso", str(SCENES[kind]), "--to", str(to)],
                          check=True, capture_output=True, text=True).stdout
    lines = text.splitlines()
    how = lines[0].lstrip("# ")
    rows = list(csv.reader(lines[1:]))
    head = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return how, {h: data[:, k] for k, h in enumerate(head)}


def summary(log):
    m = re.search(r"(\d+) particles, (\d+) steps, ([\d.]+) s wall", log.read_text())
    return (int(m.group(1)), int(m.group(2)), float(m.group(3))) if m else (0, 0, float("nan"))


def at(dd, values, target):
    """Mean of the values with d/D within ±0.01 of target (NaN if none)."""
    sel = np.abs(dd - target) <= 0.01
    return float(np.mean(values[sel])) if sel.any() else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", action="append", required=True, help="KIND:SPACING=DIR")
    ap.add_argument("--out", default=str(ROOT / "docs/spudcan"))
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases = {}
    for c in args.case:
        spec, d = c.split("=")
        kind, dd = spec.split(":")
        cases.setdefault(kind, []).append((float(dd), pathlib.Path(d)))
    table = ["| case | Δd [m] | particles | steps | wall [s] | quantity | SPH | paper | ratio | ISO 19905-1 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    cost = []
    for kind, runs in cases.items():
        runs.sort(reverse=True)
        to = 0.67 if kind == "sand" else 0.8
        how, curve = iso(kind, to + 0.05)
        print(f"{kind}: {how}")
        series = {dd: read_series(d / "series.csv") for dd, d in runs}
        # resistance
        fig, ax = plt.subplots(figsize=(6, 6))
        for dd, d in runs:
            s = series[dd]
            ax.plot(s["resistance"] / 1e3, s["penetration_over_diameter"], label=f"SPH Δd = {dd} m")
        for name in curve:
            if name.startswith("iso"):
                label = "ISO 19905-1 " + name.replace("iso_", "").replace("phi_", "φ = ").replace("deg", "°").split(" [")[0]
                ax.plot(curve[name] / 1e3, curve["penetration_over_diameter [-]"], "--", label=label)
        if kind == "sand":
            for x, v in PAPER["sand"]:
                ax.plot(v / 1e3, x, "ks", label="Wu et al. (2018)")
        ax.set_xlabel("resistance F / (π D²/4) [kPa]")
        ax.set_ylabel("d / D [-]")
        ax.set_ylim(to + 0.05, -0.2)
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"Spudcan in {kind}: resistance")
        fig.tight_layout()
        fig.savefig(out / f"{kind}_resistance.png", dpi=110)
        plt.close(fig)
        # excess pore pressure
        fig, ax = plt.subplots(figsize=(6, 6))
        for dd, d in runs:
            s = series[dd]
            l, = ax.plot(s["excess_pore_pressure_base"] / 1e3, s["penetration_over_diameter"], label=f"below the base, Δd = {dd} m")
            ax.plot(s["max_excess_pore_pressure"] / 1e3, s["penetration_over_diameter"], ":", color=l.get_color(),
                    label=f"domain maximum, Δd = {dd} m")
        if kind == "clay":
            ax.plot([v / 1e3 for _, v in PAPER["clay"]], [x for x, _ in PAPER["clay"]], "ks", label="Wu et al. (2018)")
        ax.set_xlabel("excess pore pressure [kPa]")
        ax.set_ylabel("d / D [-]")
        ax.set_ylim(to + 0.05, -0.2)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"Spudcan in {kind}: excess pore pressure")
        fig.tight_layout()
        fig.savefig(out / f"{kind}_excess_pore_pressure.png", dpi=110)
        plt.close(fig)
        # table
        iso_dd = curve["penetration_over_diameter [-]"]
        for dd, d in runs:
            s = series[dd]
            n, steps, wall = summary(pathlib.Path(str(d) + ".log"))
            x = s["penetration_over_diameter"]
            if kind == "sand":
                checks = [("resistance at d/D = 0.3 [kPa]", s["resistance"], 0.3, 550e3)]
            else:
                checks = [("excess pore pressure below the base at d/D = 0.4 [kPa]", s["excess_pore_pressure_base"], 0.4, 60e3),
                          ("excess pore pressure below the base at d/D = 0.8 [kPa]", s["excess_pore_pressure_base"], 0.8, 130e3),
                          ("resistance at d/D = 0.8 [kPa]", s["resistance"], 0.8, None)]
            for q, vals, target, paper in checks:
                v = at(x, vals, target)
                iso_values = [np.interp(target, iso_dd, curve[c]) for c in curve if c.startswith("iso")] if "resistance" in q else []
                isos = [f"{i / 1e3:.0f}" for i in iso_values] or ["–"]
                table.append(f"| {kind} | {dd} | {n} | {steps} | {wall:.0f} | {q} | {v / 1e3:.0f} | "
                             f"{f'{paper / 1e3:.0f}' if paper else '–'} | "
                             f"{f'{v / paper:.2f}' if paper else '–'} | {' / '.join(isos)} |")
                # the reference: the paper's value, else a single ISO 19905-1 value (the clay's
                # resistance); the sand's two ISO curves bound a band and are not one reference
                ref, source = (paper, "Wu et al. (2018)") if paper else \
                    ((iso_values[0], "ISO 19905-1") if len(iso_values) == 1 else (None, None))
                if ref:
                    cost.append({"kind": kind, "scene": SCENES[kind].stem, "spacing_m": dd, "particles": n, "steps": steps,
                                 "wall_s": wall, "to_d_over_d": float(np.max(x)), "quantity": q.replace(" [kPa]", ""), "sph_kpa": v / 1e3,
                                 "reference_kpa": ref / 1e3, "reference": source, "relative_error": abs(v / ref - 1.0)})
        cost_plot(out, kind, [c for c in cost if c["kind"] == kind])
        # field pictures from the finest run that reaches the depth (a finest
        # run cut short, as the sand's 0.125 m one, leaves the deeper ones to the next)
        diameter = tomllib.loads(SCENES[kind].read_text())["bodies"][0]["shape"]["diameter_m"]
        for target in ([0.4] if kind == "sand" else [0.4, 0.8]) + ([0.67] if kind == "sand" else []):
            reach = [(dd, d) for dd, d in runs if np.max(series[dd]["penetration_over_diameter"]) >= target - 0.01
                     and (d / "water.pvd").exists()]
            if not reach:
                continue
            dd, d = min(reach, key=lambda r: float(r[0]))
            s = series[dd]
            snaps = snapshots(d, "water")
            t_at = np.interp(target, s["penetration_over_diameter"], s["time"])
            t, f = min(snaps, key=lambda p: abs(p[0] - t_at))
            ddt = float(np.interp(t, s["time"], s["penetration_over_diameter"]))
            v = read_vtu(f)
            p = v["points"]
            zc = 2 if np.ptp(p[:, 1]) == 0.0 else 1  # (r, 0, z) or (r, z, 0)
            keep = p[:, 0] <= 1.5 * diameter
            p, u = p[keep][:, [0, zc]], v["excess_pore_pressure_Pa"][keep] / 1e3
            fig, ax = plt.subplots(figsize=(8, 5))
            lim = max(np.percentile(np.abs(u), 99.5), 1e-3)
            sc = ax.scatter(p[:, 0], p[:, 1], c=u, s=4 if dd < 0.3 else 12, cmap="coolwarm", vmin=-lim, vmax=lim)
            fig.colorbar(sc, ax=ax, label="excess pore pressure [kPa]")
            ax.set_aspect("equal")
            ax.set_xlabel("r [m]")
            ax.set_ylabel("z [m]")
            ax.set_title(f"{kind}, Δd = {dd} m: pore water at t = {t:.1f} s, d/D = {ddt:.2f}")
            fig.tight_layout()
            name = f"{kind}_field_{int(round(target * 100)):03d}.png"
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
            print(f"{name}: t = {t} s, d/D = {ddt:.3f}, max {u.max():.1f} kPa")
    write_cost(out / "cost.csv", cost)
    print("\n".join(table))


def cost_plot(out, kind, rows):
    """OUT/KIND_cost.png: each quantity's relative error against its reference over the run's wall time."""
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for q in dict.fromkeys(r["quantity"] for r in rows):
        pts = sorted((r["wall_s"], r["relative_error"], r["spacing_m"]) for r in rows if r["quantity"] == q)
        ref = next(r["reference"] for r in rows if r["quantity"] == q)
        ax.loglog([p[0] for p in pts], [max(p[1], 1e-4) for p in pts], "o-", label=f"{q} (against {ref})")
        for w, e, dd in pts:
            ax.annotate(f"Δd {dd} m", (w, max(e, 1e-4)), textcoords="offset points", xytext=(4, 4), fontsize=7)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("wall time of the run [s] (2 threads)")
    ax.set_ylabel("|SPH / reference − 1|")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"Spudcan in {kind}: error against wall time")
    fig.tight_layout()
    fig.savefig(out / f"{kind}_cost.png", dpi=110)
    plt.close(fig)


def write_cost(path, rows):
    """The cost table (one row per run and quantity) that fmu-build puts in each FMU's documentation."""
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    rows = [{**r, "commit": commit} for r in rows]
    keys = ["commit", "kind", "scene", "spacing_m", "particles", "steps", "wall_s", "to_d_over_d", "quantity", "sph_kpa", "reference_kpa",
            "reference", "relative_error"]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.4g}" if isinstance(r[k], float) else r[k]) for k in keys})


if __name__ == "__main__":
    main()
