#!/usr/bin/env python3
"""Spudcan penetration through an FMI master: the README's main job.

FMPy's `simulate_fmu` steps a spudcan FMU in velocity control (a constant
downward `velocity` input, held over each communication step) from its
scene's start (tip at the mudline) to the target d/D, read from the FMU's own
`penetration_over_diameter` output, and writes

    OUT/penetration.csv   time [s], penetration_over_diameter [-], penetration [m],
                          resistance_force [N], resistance [Pa], pore_pressure_base [Pa],
                          excess_pore_pressure_base [Pa], max_excess_pore_pressure [Pa],
                          stable_time_step [s]
    OUT/penetration.png   resistance and excess pore pressure against d/D, beside
                          the ISO 19905-1 curves of the FMU's scene (`mudline iso`,
                          when target/release/mudline is built) and the paper's
                          points (Wu et al. 2018)

Each FMU runs one scene (`fmu-build` makes target/fmu/Spudcan.fmu for the
sand and SpudcanClay.fmu for the clay); the speed defaults to that FMU's
`velocity` start value, the scene's own.

    python examples/spudcan_penetration.py             # sand, scene's spacing, to d/D = 0.67
    python examples/spudcan_penetration.py --short     # Δd = 0.5 m, to d/D = 0.3 (about a minute)
    python examples/spudcan_penetration.py --scene clay --to 0.8
"""

import argparse
import csv
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUTPUTS = ["penetration_over_diameter", "penetration", "resistance_force", "resistance", "pore_pressure_base",
           "excess_pore_pressure_base", "max_excess_pore_pressure", "stable_time_step"]
FMUS = {"sand": "Spudcan.fmu", "clay": "SpudcanClay.fmu"}
SCENES = {"sand": ROOT / "examples/scenes/spudcan_sand.toml", "clay": ROOT / "examples/scenes/spudcan_clay.toml"}
# Wu et al. (2018): sand resistance ≈ 550 kPa at d/D ≈ 0.3 (Fig. 14); clay maximum excess pore
# pressure below the spudcan ≈ 60 kPa at d/D = 0.4 and ≈ 130 kPa at d/D = 0.8 (Fig. 20).
PAPER_RESISTANCE = {"sand": [(0.3, 550e3)], "clay": []}
PAPER_EXCESS = {"sand": [], "clay": [(0.4, 60e3), (0.8, 130e3)]}
UNITS = {"penetration_over_diameter": "-", "penetration": "m", "resistance_force": "N", "resistance": "Pa",
         "pore_pressure_base": "Pa", "excess_pore_pressure_base": "Pa", "max_excess_pore_pressure": "Pa",
         "stable_time_step": "s"}


def iso_curves(exe, scene, to):
    """The ISO 19905-1 resistance curves of a scene from `mudline iso` (label → (d/D, Pa)), or {} and why."""
    if not exe.is_file():
        return {}, f"{exe} not built (cargo build --release): no ISO 19905-1 curves"
    text = subprocess.run([str(exe), "iso", str(scene), "--to", str(to)],
                          check=True, capture_output=True, text=True).stdout
    rows = list(csv.reader(line for line in text.splitlines() if not line.startswith("#")))
    head, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    curves = {}
    for k, name in enumerate(head):
        if name.startswith("iso"):
            label = "ISO 19905-1 " + name.split(" [")[0].replace("iso_", "").replace("phi_", "φ = ").replace("deg", "°")
            curves[label] = (data[:, 0], data[:, k])
    return curves, None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="sand", choices=sorted(FMUS),
                    help="the scene, i.e. which FMU: sand (Spudcan.fmu) or clay (SpudcanClay.fmu)")
    ap.add_argument("--fmu", help="an FMU to run instead (e.g. one built with fmu-build --scene FILE --out FILE.fmu)")
    ap.add_argument("--spacing", type=float, help="particle spacing [m] (default: the scene's; 0.5 with --short)")
    ap.add_argument("--velocity", type=float, help="downward speed [m/s] (default: the scene's)")
    ap.add_argument("--to", type=float, help="stop at this d/D (default 0.67; 0.3 with --short)")
    ap.add_argument("--step", type=float, default=0.1, help="communication step [s]")
    ap.add_argument("--short", action="store_true", help="coarse and shallow: a quick check")
    ap.add_argument("--out", default=str(ROOT / "out" / "penetration"))
    args = ap.parse_args()

    from fmpy import read_model_description, simulate_fmu

    target_dir = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    fmu = args.fmu or str((ROOT / target_dir) / "fmu" / FMUS[args.scene])
    md = read_model_description(fmu)
    # the FMU's start values are its own scene's
    start = {v.name: v.start for v in md.modelVariables}
    spacing = args.spacing or (0.5 if args.short else None)
    target = args.to or (0.3 if args.short else 0.67)
    velocity = args.velocity or float(start["velocity"])
    if not velocity > 0.0:
        sys.exit(f"--velocity must be > 0 m/s (downward), got {velocity}")
    diameter = float(start["diameter"])
    # an upper bound (the widest section trails the tip by Lb < D/2): the run
    # stops at the first communication point past the target d/D
    stop_time = (target + 0.5) * diameter / velocity + 1.0

    start_values = {"spacing": spacing} if spacing else {}
    signal = np.array([(0.0, velocity, 0.0)],
                      dtype=[("time", np.float64), ("velocity", np.float64), ("load", np.float64)])

    label = md.modelName
    print(f"{fmu}: {label} (D = {diameter} m), spacing {spacing or 'of the scene'}, {velocity} m/s, to d/D = {target}")
    t0 = time.time()

    def below_target(_time, recorder):
        # False stops the run: the last recorded d/D has reached the target
        k = [c[0] for c in recorder.cols].index("penetration_over_diameter")
        return not recorder.rows or recorder.rows[-1][k] < target

    r = simulate_fmu(fmu, start_time=0.0, stop_time=stop_time, output_interval=args.step, input=signal,
                     start_values=start_values, output=OUTPUTS, step_finished=below_target)
    wall = time.time() - t0
    dd = r["penetration_over_diameter"]
    print(f"{len(r)} rows in {wall:.1f} s wall; last d/D = {dd[-1]:.3f}, "
          f"resistance {r['resistance'][-1] / 1e3:.1f} kPa")
    if dd[-1] < target:
        print(f"warning: stopped at d/D = {dd[-1]:.3f} before the target {target} (stop time {stop_time:.1f} s)")

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "penetration.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]"] + [f"{n} [{UNITS[n]}]" for n in OUTPUTS])
        # by name: FMPy orders the result's columns as the model description does
        for i in range(len(r)):
            w.writerow([repr(float(r["time"][i]))] + [repr(float(r[n][i])) for n in OUTPUTS])
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"wrote {out / 'penetration.csv'} (matplotlib missing: no plot)")
        return
    # the references of the FMU's scene (none for an FMU given with --fmu)
    kind = None if args.fmu else args.scene
    curves = {}
    if kind:
        curves, why = iso_curves(target_dir / "release" / "mudline", SCENES[kind], max(target, float(dd[-1])) + 0.05)
        if why:
            print(f"note: {why}")
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 5), sharey=True)
    a.plot(r["resistance"] / 1e3, dd, label="SPH (FMU)")
    for name, (x, q) in curves.items():
        a.plot(q / 1e3, x, "--", label=name)
    for k, (x, q) in enumerate(PAPER_RESISTANCE.get(kind, [])):
        a.plot(q / 1e3, x, "ks", label="Wu et al. (2018)" if k == 0 else None)
    a.set_xlabel("resistance [kPa]")
    a.set_ylabel("d / D [-]")
    a.set_ylim(max(target, float(dd[-1])) + 0.05, min(float(dd[0]), 0.0))
    a.legend()
    b.plot(r["excess_pore_pressure_base"] / 1e3, dd, label="below the base centre")
    b.plot(r["max_excess_pore_pressure"] / 1e3, dd, label="maximum in the domain")
    for k, (x, u) in enumerate(PAPER_EXCESS.get(kind, [])):
        b.plot(u / 1e3, x, "ks", label="Wu et al. (2018), maximum below the spudcan" if k == 0 else None)
    b.set_xlabel("excess pore pressure [kPa]")
    b.legend()
    for ax in (a, b):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{label}.fmu, {velocity} m/s (FMPy master)")
    fig.tight_layout()
    fig.savefig(out / "penetration.png", dpi=120)
    print(f"wrote {out / 'penetration.csv'} and {out / 'penetration.png'}")


if __name__ == "__main__":
    main()
