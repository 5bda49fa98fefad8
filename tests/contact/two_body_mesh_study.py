#!/usr/bin/python3
"""Where the two-body test's early error comes from (docs/validation.md): the FEM patch's problem
is one-dimensional (uniform along the face), so a 1-D P1 FEM with the same element sizes normal to
the face, consistent mass and Crank-Nicolson reproduces fem_solver's probes to 4 digits (0.9724 K,
0.1261 K at hc = 1e6 on the 40 x 40 mesh). Varying the step and the mesh separates time from space.
Not a ctest: the measurement behind launch/meshes/two_body_graded.geo and the scene's time step.

usage: tests/contact/two_body_mesh_study.py   (numpy, scipy; about 20 s)"""

import sys
from pathlib import Path

import numpy as np
from scipy.linalg import solve_banded

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "launch"))
from analytic import RobinSlab  # noqa: E402

K, RHO, CP = 88.0, 15250.0, 292.0  # WC
L, WINDOW, END = 0.3e-3, 5e-6, 1.5e-3  # [m], [s], [s]


def uniform(n):
    return np.linspace(0, L, n + 1)


def graded(near, growth, far):
    """two_body_graded.geo: `near` elements over [0, L/2] growing by `growth`, `far` over [L/2, L]."""
    h = growth ** np.arange(near)
    h *= (L / 2) / h.sum()
    return np.concatenate([[0], np.cumsum(h), np.linspace(L / 2, L, far + 1)[1:]])


def largest_errors(y, hc, dt):
    """Largest |T - series| at the window ends [K]: interface node, centre node."""
    n = len(y)
    main, upper = np.zeros(n), np.zeros(n - 1)  # stiffness + Robin, tridiagonal
    m_main, m_upper = np.zeros(n), np.zeros(n - 1)  # consistent mass
    for e, h in enumerate(np.diff(y)):
        main[e:e + 2] += K / h
        upper[e] -= K / h
        m_main[e:e + 2] += RHO * CP * h / 3
        m_upper[e] += RHO * CP * h / 6
    main[0] += hc
    load = np.zeros(n)
    load[0] = hc * 1000.0
    system = np.zeros((3, n))
    system[0, 1:] = m_upper / dt + 0.5 * upper
    system[1] = m_main / dt + 0.5 * main
    system[2, :-1] = system[0, 1:]
    r_main, r_upper = m_main / dt - 0.5 * main, m_upper / dt - 0.5 * upper
    slab = RobinSlab(L, K, K / (RHO * CP), hc, 20.0, 1000.0)
    centre = int(np.argmin(abs(y - L / 2)))
    t_node = np.full(n, 20.0)
    worst = [0.0, 0.0]
    per_window = int(round(WINDOW / dt))
    for step in range(1, int(round(END / dt)) + 1):
        rhs = r_main * t_node + load
        rhs[:-1] += r_upper * t_node[1:]
        rhs[1:] += r_upper * t_node[:-1]
        t_node = solve_banded((1, 1), system, rhs)
        if step % per_window == 0:
            t = step * dt
            worst[0] = max(worst[0], abs(t_node[0] - slab.temperature(0.0, t)))
            worst[1] = max(worst[1], abs(t_node[centre] - slab.temperature(y[centre], t)))
    return worst


def main():
    cases = [("uniform 40 (7.5 um)", uniform(40), (5e-7, 1e-7, 2.5e-8)),
             ("uniform 80 (3.75 um)", uniform(80), (5e-7, 1e-7)),
             ("graded 64 x 1.02 + 25 (1.18 .. 4.09 um, 6 um)", graded(64, 1.02, 25), (5e-7, 2.5e-7, 1e-7, 5e-8))]
    print("| mesh normal to the face | FEM step [s] | hc [W/(m2 K)] | interface node [K] | centre node [K] |")
    print("|---|---|---|---|---|")
    for name, y, steps in cases:
        for dt in steps:
            for hc in (1e6, 1e7, 1e8):
                interface, centre = largest_errors(y, hc, dt)
                print(f"| {name} | {dt:g} | {hc:g} | {interface:.4f} | {centre:.4f} |", flush=True)


if __name__ == "__main__":
    main()
