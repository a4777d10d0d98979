#!/usr/bin/env python3
"""Jack-up preload: a co-simulation of one jack-up leg on the Spudcan FMU.

The master (this script) models the structure: the hull's share of weight on
one leg, carried by a leg of axial stiffness k (with light structural damping)
down to the spudcan, which the FMU computes in load control.

1. Jacking: the jacks drive the leg down at a set speed until the spudcan has
   found the seabed (the soil resists with half the hull's weight W0).
2. Preload: from then on the hull hangs on the leg (mass M, weight W(t)): its
   weight comes on fully, ballast is pumped in steps (each ramped in over
   half its phase), the full preload is held, and the ballast is dumped.

Each communication step the master

    1. sends the leg force  F = k (u_hull - u_spudcan) + c (v_hull - v_spudcan)
       to the FMU's `load` input (downward positive),
    2. calls doStep(t, H),
    3. reads back `tip_depth`, `spudcan_velocity`, `resistance_force`, pore pressures,
    4. moves the hull over the step (prescribed while jacking, M u'' = W - F after).

It writes a CSV of the run and a PNG of load against penetration.

    python examples/jackup_preload.py --short        # a quick run (coarse, short)
    python examples/jackup_preload.py                # finer, slower schedule

Uses FMPy's FMU2Slave API (instantiate, setReal, doStep, getReal).
"""

import argparse
import csv
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
G = 9.81


def schedule(t, start, phases):
    """Weight on the leg [N] at time t after the preload began with weight
    `start`. phases = [(duration s, weight N), ...]: each ramps linearly from
    the previous weight to its own over its first half, then holds it."""
    t0, prev = 0.0, start
    for duration, weight in phases:
        if t < t0 + duration:
            s = min(1.0, (t - t0) / (0.5 * duration))
            return prev + (weight - prev) * s
        t0, prev = t0 + duration, weight
    return phases[-1][1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--short", action="store_true", help="coarse spacing and short phases (seconds of wall time)")
    ap.add_argument("--fmu", help="the spudcan FMU (default: the --scene's, target/fmu/Spudcan.fmu for sand)")
    ap.add_argument("--out", default=str(ROOT / "out" / "jackup"), help="folder for the CSV and the PNG")
    ap.add_argument("--scene", default="sand", choices=["sand", "clay"],
                    help="which scene's FMU: sand (Spudcan.fmu) or clay (SpudcanClay.fmu)")
    ap.add_argument("--spacing", type=float, help="particle spacing [m] (default 0.4 with --short, else 0.3)")
    ap.add_argument("--step", type=float, default=0.005,
                    help="communication step [s]; explicit coupling of the leg spring to the spudcan's mass needs it "
                         "well below their period")
    ap.add_argument("--phase", type=float, help="duration of each preload phase [s] (default 0.3 with --short, else 0.5)")
    ap.add_argument("--hold", type=float,
                    help="how long the full preload is held [s] (default 8 with --short, else 20)")
    ap.add_argument("--hull-weight", type=float, default=3.0e6, help="hull weight on the leg before preload [N]")
    ap.add_argument("--ballast", type=float, default=2.0e6, help="ballast added per preload step [N]")
    ap.add_argument("--ballast-steps", type=int, default=3, help="number of preload steps")
    ap.add_argument("--leg-stiffness", type=float, default=2.0e8,
                    help="axial stiffness of leg and jacking system [N/m]")
    ap.add_argument("--damping-ratio", type=float, default=0.05, help="structural damping ratio of the leg [-]")
    ap.add_argument("--jack-speed", type=float, default=0.5, help="speed of the leg while jacking down [m/s]")
    ap.add_argument("--max-jacking", type=float, default=3.0, help="give up if jacking takes longer [s]")
    ap.add_argument("--spudcan-damping", type=float, default=2.0e6,
                    help="the spudcan's damping in load control [N s/m], set through the FMU's spudcan_damping_ratio "
                         "(its default, 1: critical damping against the soil, makes the descent through the water slow)")
    args = ap.parse_args()

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    spacing = args.spacing or (0.4 if args.short else 0.3)
    h = args.step
    phase = args.phase or (0.3 if args.short else 0.5)
    hold = args.hold or (8.0 if args.short else 20.0)

    w0 = args.hull_weight
    w_full = w0 + args.ballast_steps * args.ballast
    phases = [(phase, w0)]  # settle under the hull's weight
    phases += [(phase, w0 + i * args.ballast) for i in range(1, args.ballast_steps + 1)]
    phases += [(hold, w_full), (phase, w0)]  # hold the full preload, then dump the ballast
    t_preload = sum(d for d, _ in phases)

    k = args.leg_stiffness
    m_hull = w_full / G  # mass hanging on the leg (taken at full preload)
    c = 2.0 * args.damping_ratio * math.sqrt(k * m_hull)
    n_sub = max(1, math.ceil(h / (2 * math.pi * math.sqrt(m_hull / k) / 100)))

    fmu_file = args.fmu or str(ROOT / "target" / "fmu" / {"sand": "Spudcan.fmu", "clay": "SpudcanClay.fmu"}[args.scene])
    md = read_model_description(fmu_file)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    diameter = float(next(v.start for v in md.modelVariables if v.name == "diameter"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_file),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="leg")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setBoolean([vr["load_control"]], [True])
    fmu.setReal([vr["spacing"]], [spacing])
    fmu.setReal([vr["load"]], [0.0])
    fmu.enterInitializationMode()
    # spudcan_damping is calculated: the ratio times critical damping 2 sqrt(E D m)
    damping, ratio = fmu.getReal([vr["spudcan_damping"], vr["spudcan_damping_ratio"]])
    fmu.setReal([vr["spudcan_damping_ratio"]], [args.spudcan_damping * ratio / damping])
    fmu.exitInitializationMode()

    names = ["penetration", "tip_depth", "resistance_force", "spudcan_velocity", "pore_pressure_base",
             "excess_pore_pressure_base"]
    refs = [vr[n] for n in names]
    out = dict(zip(names, fmu.getReal(refs)))
    tip0 = out["tip_depth"]

    u_s = v_s = 0.0  # spudcan displacement and velocity, downward positive
    u_h = v_h = 0.0  # hull displacement and velocity (includes the leg's compression)
    jacking, t_switch = True, None
    rows, t, n, failed = [], 0.0, 0, None
    print(f"jack-up preload: spacing {spacing} m, H = {h} s, leg k = {k:.3g} N/m, c = {c:.3g} N s/m, "
          f"hull mass {m_hull:.3g} kg, preload {w0:.3g} -> {w_full:.3g} N")

    def record(w, leg):
        rows.append([t, "jacking" if jacking else "preload", w, leg, out["penetration"], out["tip_depth"],
                     out["resistance_force"], u_h, u_s, out["pore_pressure_base"], out["excess_pore_pressure_base"]])

    while True:
        leg = k * (u_h - u_s) + c * (v_h - v_s)
        if jacking and out["resistance_force"] >= 0.5 * w0:
            # the jacks stop: the hull hangs on the leg, its weight taken over from the jacks' push
            jacking, t_switch, w_switch = False, t, leg
            print(f"t = {t:.3f} s: the spudcan is on the seabed (tip depth {out['tip_depth']:.3f} m, leg load "
                  f"{leg:.3g} N); preloading")
        if jacking and t > args.max_jacking:
            failed = f"jacking: the leg did not take the hull weight within {args.max_jacking} s"
            break
        if not jacking and t - t_switch >= t_preload - 1e-9:
            break
        w = w0 if jacking else schedule(t - t_switch, w_switch, phases)
        record(w, leg)
        fmu.setReal([vr["load"]], [leg])
        try:
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except Exception as e:  # the FMU logged the solver's diagnosis
            failed = f"doStep at t = {t:.4f} s failed: {e}"
            break
        n += 1
        t = n * h
        out = dict(zip(names, fmu.getReal(refs)))
        u_new = out["tip_depth"] - tip0
        v_s = out["spudcan_velocity"]
        if jacking:
            v_h = args.jack_speed * min(1.0, t / 0.1)  # the jacks speed up over 0.1 s
            u_h += h * v_h
        else:
            # hull over the step, the spudcan moving linearly from u_s to u_new
            dt = h / n_sub
            for i in range(n_sub):
                us = u_s + (u_new - u_s) * (i + 0.5) / n_sub
                f = w - k * (u_h - us) - c * (v_h - v_s)
                v_h += dt * f / m_hull
                u_h += dt * v_h
        u_s = u_new
    if failed is None:
        record(w, k * (u_h - u_s) + c * (v_h - v_s))
        fmu.terminate()
    fmu.freeInstance()

    out_dir = pathlib.Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    header = ["time_s", "phase", "weight_n", "leg_load_n", "penetration_m", "tip_depth_m", "resistance_force_n",
              "hull_displacement_m", "spudcan_displacement_m", "pore_pressure_base_pa", "excess_pore_pressure_base_pa"]
    csv_path = out_dir / "jackup_preload.csv"
    with open(csv_path, "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(header)
        wr.writerows(rows)
    png_path = out_dir / "jackup_preload.png"
    if rows:
        plot(rows, png_path, spacing)
    print(f"wrote {csv_path} and {png_path} ({len(rows)} rows)")
    if failed:
        print(f"error: {failed}", file=sys.stderr)
        return 1
    a = np.array([[r[0]] + r[2:] for r in rows], dtype=float)
    pre = a[np.array([r[1] == "preload" for r in rows])]
    i_max = int(np.argmax(pre[:, 1]))
    print(f"tip depth {pre[0, 4]:.3f} m under the hull weight {w0:.3g} N, {pre[i_max:, 4].max():.3f} m after "
          f"the full preload {w_full:.3g} N, {pre[-1, 4]:.3f} m after unloading to {pre[-1, 1]:.3g} N")
    # the hold of the full preload, its second half (the first lets the leg and hull come to rest)
    t_pre = pre[:, 0] - t_switch
    t_hold0 = sum(d for d, _ in phases[:-2]) + 0.5 * hold
    t_hold1 = sum(d for d, _ in phases[:-1])
    in_hold = (t_pre >= t_hold0) & (t_pre <= t_hold1)
    if in_hold.sum() >= 2:
        tip = pre[in_hold, 4]
        last = in_hold & (t_pre >= t_hold1 - 1.0)
        rate = np.polyfit(pre[last, 0], pre[last, 4], 1)[0] if last.sum() >= 2 else float("nan")
        print(f"hold of the full preload {w_full:.3g} N, its last {t_hold1 - t_hold0:.2f} s: settlement "
              f"{tip[-1] - tip[0]:+.4f} m ({100 * (tip[-1] - tip[0]) / diameter:+.3f} % of D = {diameter} m), "
              f"{1e3 * rate:+.2f} mm/s over its last second")
    return 0


def plot(rows, path, spacing):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = np.array([[r[0]] + r[2:] for r in rows], dtype=float)  # time, weight, leg, pen, tip, resistance, ...
    pre = np.array([r[1] == "preload" for r in rows])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax1.plot(a[~pre, 2] / 1e6, a[~pre, 4], color="0.6", label="leg load, jacking")
    ax1.plot(a[pre, 2] / 1e6, a[pre, 4], color="C0", label="leg load, preload (FMU input)")
    ax1.plot(a[:, 5] / 1e6, a[:, 4], color="C1", alpha=0.6, label="soil resistance (FMU output)")
    ax1.invert_yaxis()
    ax1.set_xlabel("vertical load [MN]")
    ax1.set_ylabel("spudcan tip depth below mudline [m]")
    ax1.set_title("load against penetration")
    ax1.legend()
    ax1.grid(alpha=0.3)
    ax2.plot(a[:, 0], a[:, 1] / 1e6, label="hull + ballast weight")
    ax2.plot(a[:, 0], a[:, 2] / 1e6, label="leg load")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("load [MN]")
    ax3 = ax2.twinx()
    ax3.plot(a[:, 0], a[:, 4], "k--", label="tip depth")
    ax3.set_ylabel("tip depth [m] (dashed)")
    ax3.invert_yaxis()
    ax2.legend(loc="upper left")
    ax2.set_title("jacking and preload")
    ax2.grid(alpha=0.3)
    fig.suptitle(f"Jack-up preload on the Spudcan FMU (spacing {spacing} m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
