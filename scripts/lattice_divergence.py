#!/usr/bin/env python3
"""The water's plain-gradient velocity divergence on a lattice that an isochoric flow
has stretched (docs/spudcan.md, the clay's pore pressure, item 2).

    python scripts/lattice_divergence.py

A square lattice (spacing Δd, Wendland C2 at h = 1.2 Δd, as the solver) is stretched
by F = diag(1 + e, 1/(1 + e)) (area kept), and the flow that continues the stretch,
v = (g x, −g z), is isochoric. The particle at the origin's divergence with the plain
kernel gradient divided by the square lattice's m0 = ½ tr L (the water's continuity,
`water_rates::water_continuity`) against the corrected gradient L⁻¹∇W (the soil's,
exact for a linear field); and the kernel sum Σ A W, whose time derivative the plain
form is. Prints the ratio to g and the spurious volumetric strain the plain form
integrates over the stretch, ∫ div de / (1 + e).
"""

import numpy as np

DD = 1.0
H = 1.2 * DD
ALPHA = 7.0 / (4.0 * np.pi * H * H)


def w(r):
    q = r / H
    return np.where(q < 2, ALPHA * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


def grad_factor(r):
    """(1/r) dW/dr."""
    q = r / H
    return np.where(q < 2, ALPHA * (-5.0 * q * (1 - q / 2) ** 3) / (H * H * np.maximum(q, 1e-12)), 0.0)


def at_origin(e):
    i, j = np.meshgrid(np.arange(-12, 13), np.arange(-12, 13))
    x = np.c_[i.ravel() * DD * (1 + e), j.ravel() * DD / (1 + e)]
    r = np.hypot(x[:, 0], x[:, 1])
    nb = r > 0
    d = -x[nb]  # x_a − x_b, a at the origin
    f = grad_factor(r[nb])
    area = DD * DD
    lmat = np.array([[np.sum(-area * f * d[:, 0] * d[:, 0]), np.sum(-area * f * d[:, 0] * d[:, 1])],
                     [np.sum(-area * f * d[:, 1] * d[:, 0]), np.sum(-area * f * d[:, 1] * d[:, 1])]])
    v_ab = -(x[nb] * np.array([1.0, -1.0]))  # v_a − v_b for g = 1
    plain_sum = -np.sum(area * f * (v_ab[:, 0] * d[:, 0] + v_ab[:, 1] * d[:, 1]))
    grad_v = -np.einsum("bi,bj->ij", v_ab, area * f[:, None] * d) @ np.linalg.inv(lmat)
    return lmat, plain_sum, np.trace(grad_v), area * np.sum(w(r))


def main():
    m0 = 0.5 * np.trace(at_origin(0.0)[0])
    print("| stretch e | L_xx / L_zz | plain divergence / g | corrected divergence / g | kernel sum Σ A W | spurious ε_v integrated to e |")
    print("| --- | --- | --- | --- | --- | --- |")
    es = np.linspace(0.0, 0.3, 61)
    plain = np.array([at_origin(e)[1] / m0 for e in es])
    # dε = div dt and de = g (1 + e) dt
    integrated = np.concatenate([[0.0], np.cumsum(0.5 * (plain[1:] / (1 + es[1:]) + plain[:-1] / (1 + es[:-1])) * np.diff(es))])
    for e in (0.0, 0.02, 0.05, 0.1, 0.2, 0.3):
        lmat, _, corrected, ksum = at_origin(e)
        k = int(round(e / 0.005))
        print(f"| {e:.2f} | {lmat[0, 0]:.4f} / {lmat[1, 1]:.4f} | {plain[k]:+.4f} | {corrected:+.1e} | {ksum:.4f} | {integrated[k] * 100:+.3f} % |")


if __name__ == "__main__":
    main()
