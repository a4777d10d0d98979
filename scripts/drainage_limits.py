#!/usr/bin/env python3
"""The drainage models' limits on the spudcan scenes: the coupled mixture against
the drained model (sand, over a range of k) and the undrained model (clay).

    .venv/bin/python scripts/drainage_limits.py [--spacing 0.5] [--realizations 4] [--out docs/spudcan]

Runs `target/release/mudline run` on variants of examples/scenes/spudcan_*.toml
(only soil.drainage and soil.permeability_m_s changed) and writes
OUT/drainage_limits.md: resistance (and, for the clay, excess pore pressure one
spacing below the tip) as means over d/D ± 0.02, each coupled value against its
limit model (the clay's undrained model with the scene's pore fluid and with the
coupled model's water, Kf = ρ0 cf²), with particles and wall time per run. V = v D / cv, cv = k M / γw
with M the skeleton's constrained modulus at depth D/2 below the mudline.

A single run's ±0.02 mean carries the particle noise of that run: runs that
differ only by round-off differ by up to 10 % at Δd 0.5 m. Each model is
therefore run `--realizations` times with output.series_interval_s 0.1, 0.0975,
0.1025, 0.095, ... s (the output times cut the steps, so the runs differ by
round-off), and the table gives the mean over the runs with their range.
"""

import argparse
import pathlib
import re
import subprocess
import sys
import tempfile
import time
import tomllib

from spudcan_report import read_series
from spudcan_runs import mean_at

ROOT = pathlib.Path(__file__).resolve().parents[1]
MUDLINE = ROOT / "target" / "release" / "mudline"
SAND_K = "1,1e-1,1e-2,1e-3,1e-4,1e-5"


def variant(src, drainage, k=None, kf=None):
    """The scene's text with k (and the undrained pore fluid's Kf) changed, and the drainage
    model (applied by `--drainage`)."""
    text = src.read_text()
    if k is not None:
        text = re.sub(r"(?m)^permeability_m_s = \S+", f"permeability_m_s = {k:g}", text)
    if kf is not None:
        text = re.sub(r"(?m)^pore_fluid_bulk_modulus_pa = \S+", f"pore_fluid_bulk_modulus_pa = {kf:.6g}", text)
    return text, drainage


def series_interval(j):
    """The j-th realization's series interval [s]: 0.1, 0.0975, 0.1025, 0.095, 0.105, ..."""
    if j == 0:
        return 0.1
    step = 0.0025 * ((j + 1) // 2)
    return 0.1 - step if j % 2 else 0.1 + step


def run(name, model, spacing, out_root, end_s=None, realization=0):
    text, drainage = model
    text = re.sub(r"(?m)^series_interval_s = \S+", f"series_interval_s = {series_interval(realization):g}", text)
    name = f"{name}_r{realization}"
    scene = out_root / f"{name}.toml"
    scene.write_text(text)
    out = out_root / name
    t0 = time.time()
    # --drainage coupled also fills the pores with water particles
    cmd = [str(MUDLINE), "run", str(scene), "--out", str(out), "--spacing", str(spacing), "--no-snapshots", "--drainage", drainage]
    if end_s is not None:
        cmd += ["--end-time", str(end_s)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    # a run the solver stopped keeps its series up to the stop: it counts at
    # the depths it reached and the table names it
    stop = re.search(r"the solver stopped at t = (\S+) s", p.stderr)
    if p.returncode != 0 and not (stop and (out / "series.csv").exists()):
        sys.exit(f"{name}: mudline run failed:\n{p.stdout}\n{p.stderr}")
    m = re.search(r"(\d+) particles, (\d+) steps", p.stdout + p.stderr)
    col = read_series(out / "series.csv")
    stopped = None
    if p.returncode != 0:
        stopped = (float(stop.group(1)), col["penetration_over_diameter"][-1])
    print(f"{name}: {m.group(1) if m else '?'} particles, {wall:.0f} s wall"
          + (f", stopped at t = {stopped[0]:.2f} s (d/D {stopped[1]:.2f})" if stopped else ""), flush=True)
    return {"series": col, "particles": int(m.group(1)) if m else 0, "wall_s": wall, "name": name, "stopped": stopped}


def consolidation_number(scene, k):
    so, body = scene["soil"], scene["bodies"][0]
    d = body["shape"]["diameter_m"]
    v = -body["motion"]["table"][0][2]
    e = so["youngs_modulus_pa"] + so.get("youngs_modulus_gradient_pa_m", 0.0) * d / 2
    nu = so["poisson_ratio"]
    m = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    cv = k * m / (scene["water"]["density_kg_m3"] * scene["simulation"]["gravity_m_s2"])
    return v * d / cv


def ensemble(n, name, model, spacing, out_root, end_s=None):
    """`n` runs of one model that differ by round-off (their series intervals)."""
    return [run(name, model, spacing, out_root, end_s, j) for j in range(n)]


def stats(runs, what, dd):
    """(mean, min, max) over the runs of the ±0.02 mean at d/D `dd`."""
    v = [x for x in (mean_at(r["series"], what, dd) for r in runs) if x == x]
    if not v:
        return float("nan"), float("nan"), float("nan")
    return sum(v) / len(v), min(v), max(v)


def cell(st, ref=None):
    """A table cell in kPa: mean (range), and the mean's offset from `ref`."""
    m, lo, hi = st
    text = f"{m / 1e3:.0f} ({lo / 1e3:.0f}–{hi / 1e3:.0f})"
    return text if ref is None else f"{text} {100 * (m / ref - 1):+.0f} %"


def wall(runs):
    return sum(r["wall_s"] for r in runs) / len(runs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spacing", type=float, default=0.5, help="particle spacing of every run [m]")
    ap.add_argument("--realizations", type=int, default=4, help="runs per model that differ by round-off (≥ 1)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "spudcan"), help="folder for drainage_limits.md")
    ap.add_argument("--scenes", default="sand,clay", help="which tables: sand, clay or both")
    ap.add_argument("--sand-k", default=SAND_K, help="the coupled sand's permeabilities [m/s]")
    args = ap.parse_args()
    if args.realizations < 1:
        sys.exit("--realizations: at least 1")
    if not MUDLINE.exists():
        sys.exit(f"{MUDLINE} missing: cargo build --release")
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "src", "examples"], capture_output=True, text=True).stdout.strip()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="drainage_limits_"))
    sand_src, clay_src = ROOT / "examples/scenes/spudcan_sand.toml", ROOT / "examples/scenes/spudcan_clay.toml"
    sand, clay = tomllib.loads(sand_src.read_text()), tomllib.loads(clay_src.read_text())
    n = args.realizations
    scenes = set(args.scenes.split(","))
    if not scenes <= {"sand", "clay"}:
        sys.exit("--scenes: sand, clay or sand,clay")

    lines = [
        "# Drainage models: the coupled mixture against its limits",
        "",
        f"Generated by `scripts/drainage_limits.py --spacing {args.spacing} --realizations {n}"
        + (f" --scenes {args.scenes}" if scenes != {"sand", "clay"} else "") + (f" --sand-k {args.sand_k}" if args.sand_k != SAND_K else "")
        + f"` at commit {commit}"
        + (" (with uncommitted changes)" if dirty else "") + ".",
        "Means over d/D ± 0.02 at the scenes' speeds; coupled = `--drainage coupled` (water particles in the",
        "pores and above the soil), the others carry the pore water in the soil particles. V = v D / cv.",
        f"Each value is the mean over {n} runs that differ by round-off (series intervals "
        + ", ".join(f"{series_interval(j):g}" for j in range(n)) + " s), with the runs' range in brackets;",
        "the offsets and ratios are of the means. Wall times are per run.",
        "",
    ]

    drained, all_sand, und, und_w, cou = [], [], [], [], []
    if "sand" in scenes:
        sand_end = 12.0  # d/D 0.32 at 0.2 m/s [s]
        drained = ensemble(n, "sand_drained", variant(sand_src, "drained"), args.spacing, tmp, sand_end)
        dds = [0.1, 0.2, 0.3]
        lines += ["## Sand: coupled over k against drained", "",
                  "| model | k [m/s] | V | " + " | ".join(f"R at d/D {d} [kPa]" for d in dds) + " | particles | wall [s] |",
                  "| --- | --- | --- | " + " | ".join("---" for _ in dds) + " | --- | --- |"]
        ref = [stats(drained, "resistance", d) for d in dds]
        lines.append("| drained | – | – | " + " | ".join(cell(r) for r in ref) + f" | {drained[0]['particles']} | {wall(drained):.0f} |")
        for k in [float(x) for x in args.sand_k.split(",")]:
            runs = ensemble(n, f"sand_coupled_k{k:g}", variant(sand_src, "coupled", k), args.spacing, tmp, sand_end)
            all_sand += runs
            cells = " | ".join(cell(stats(runs, "resistance", d), a[0]) for d, a in zip(dds, ref))
            lines.append(f"| coupled | {k:g} | {consolidation_number(sand, k):.2g} | {cells} | {runs[0]['particles']} | {wall(runs):.0f} |")

    if "clay" in scenes:
        # the coupled model's undrained limit has its own pore fluid, the weakly
        # compressible water (Kf = ρ0 cf²), not the scene's Kf
        kf_scene = clay["soil"]["pore_fluid_bulk_modulus_pa"]
        kf_water = clay["water"]["density_kg_m3"] * clay["water"]["sound_speed_m_s"] ** 2
        und = ensemble(n, "clay_undrained", variant(clay_src, "undrained"), args.spacing, tmp)
        und_w = ensemble(n, "clay_undrained_kf_water", variant(clay_src, "undrained", kf=kf_water), args.spacing, tmp)
        cou = ensemble(n, "clay_coupled", variant(clay_src, "coupled"), args.spacing, tmp)
        k = clay["soil"]["permeability_m_s"]
        lines += ["", f"## Clay: coupled against undrained (k = {k:g} m/s, V = {consolidation_number(clay, k):.2g})", "",
                  f"The undrained model with the scene's pore fluid (Kf = {kf_scene:.3g} Pa) and with the coupled model's",
                  f"water (Kf = ρ0 cf² = {kf_water:.3g} Pa), the coupled model's own undrained limit.", "",
                  f"| quantity | d/D | undrained, Kf {kf_scene:.3g} Pa | undrained, Kf {kf_water:.3g} Pa | coupled | coupled / undrained (scene's Kf) | coupled / undrained (water's Kf) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for what, label in [("resistance", "resistance [kPa]"), ("excess_pore_pressure_base", "excess pore pressure below the base [kPa]")]:
            for d in [0.4, 0.8]:
                a, aw, b = (stats(r, what, d) for r in (und, und_w, cou))
                lines.append(f"| {label} | {d} | {cell(a)} | {cell(aw)} | {cell(b)} | {b[0] / a[0]:.2f} | {b[0] / aw[0]:.2f} |")
        lines += ["", f"Wall time per run: undrained {wall(und):.0f} s and {wall(und_w):.0f} s ({und[0]['particles']} particles), coupled "
                  f"{wall(cou):.0f} s ({cou[0]['particles']} particles).", ""]
    stops = [r for r in drained + und + und_w + cou + all_sand if r["stopped"]]
    if stops:
        lines += ["", "Runs the solver stopped (unstable; each counts at the depths it reached): "
                  + "; ".join(f"{r['name']} at t = {r['stopped'][0]:.2f} s, d/D {r['stopped'][1]:.2f}" for r in stops) + ".", ""]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "drainage_limits.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
