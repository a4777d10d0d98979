#!/usr/bin/env python3
"""Density error of the water's continuity when a particle crosses a porosity face.

Steady 1-D seepage through the face of a soil block: the Darcy flux q is the
same on both sides, so the water's velocity u = q / n jumps from q to q/n and a
particle's apparent density ρ = n ρ̃ must change by exactly ln(n_out / n_in).
The continuity integrates the SPH divergence, which is the kernel-smoothed
du/dx, along the particle's path: Δ ln ρ = −∫ (W * u') / u dx. Where u varies
on a shorter length than the kernel the particle spends longer on the slow
side of the smoothed divergence and the integral is off. This script
evaluates it in the continuum limit (Wendland C2, h = 1.2 Δd, lengths in Δd)
for the porosity profile the solver uses (`physics::porosity`: the Shepard
porosity blended in as the soil's kernel coverage S rises from 0.25 to 0.75)
and for wider blends.

    python3 scripts/porosity_face_crossing.py [--porosity 0.45]

Prints, per profile, the SPH and exact Δ ln ρ and the relative density error
left after one crossing. Needs numpy.
"""
import argparse

import numpy as np


def wendland_2d(r, h):
    q = r / h
    return np.where(q < 2.0, 7.0 / (4.0 * np.pi * h * h) * (1.0 - q / 2.0) ** 4 * (2.0 * q + 1.0), 0.0)


def smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--porosity", type=float, default=0.45, help="n of the soil [-] (the U-tube's 0.45)")
    n = ap.parse_args().porosity
    h = 1.2
    y = np.linspace(-2 * h, 2 * h, 2001)
    x = np.linspace(-8.0, 8.0, 3201)
    dx = x[1] - x[0]
    # the 2-D kernel integrated across the face: the divergence of a 1-D flow is smoothed by it
    w1 = np.array([wendland_2d(np.sqrt(xx * xx + y * y), h).sum() * (y[1] - y[0]) for xx in x])
    # soil's kernel coverage at x for soil filling x < 0 (the water leaves the soil towards +x)
    cover = np.cumsum(w1[::-1])[::-1] * dx

    def crossing(na):
        u = 1.0 / na
        div = np.convolve(np.gradient(u, dx), w1, mode="same") * dx
        sph = -(div / u).sum() * dx
        exact = np.log(na[-1] / na[0])
        return sph, exact, np.exp(sph - exact) - 1.0

    profiles = [("sharp step at the face", np.where(x < 0.0, n, 1.0))]
    for lo, hi in [(0.25, 0.75), (0.1, 0.9), (0.05, 0.95)]:
        label = f"smoothstep of coverage {lo}-{hi}" + (" (the solver's)" if lo == 0.25 else "")
        profiles.append((label, 1.0 - smoothstep((cover - lo) / (hi - lo)) * (1.0 - n)))
        profiles.append((f"linear in coverage {lo}-{hi}", 1.0 - np.clip((cover - lo) / (hi - lo), 0, 1) * (1.0 - n)))
    for width in [1.0, 2.0, 4.0]:
        profiles.append((f"smoothstep over {width:g} dd", 1.0 - (1.0 - n) * smoothstep((-x + width / 2) / width)))
    print(f"n = {n}, h = 1.2 dd; leaving the soil (into it: the same with the signs turned)")
    print(f"{'porosity profile':50s} {'SPH dln rho':>12s} {'exact':>8s} {'density error':>14s}")
    for label, na in profiles:
        sph, exact, err = crossing(na)
        print(f"{label:50s} {sph:+12.4f} {exact:+8.4f} {err:+14.4f}")


if __name__ == "__main__":
    main()
