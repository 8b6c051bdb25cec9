"""Independent numerical solution of the worst-case system (10), for the tests.

Shares nothing with ``fmu_switch.stability`` but the paper: the vector field
is integrated with ``scipy.integrate.solve_ivp`` (DOP853, an explicit
Runge-Kutta method, tight tolerances) one cone at a time; the cone of Lemma 1
is chosen by evaluating the switching function at a point just ahead of the
state, and the exit is located by solve_ivp's event finder on the dense
output. Nothing of the closed forms (12)-(14), the matrix exponential or the
cone order is used.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["half_turns"]


def _A(K, B):
    return np.array([[0.0, 1.0], [-K, -B]])


def _cone(dK, dB, z):
    # Lemma 1: S1 = {z2 (dK z1 + dB z2) <= 0}, S2 = complement
    return 1 if z[1] * (dK * z[0] + dB * z[1]) <= 0 else 2


def half_turns(K1, B1, K2, B2, n=2, rtol=1e-12, start="axis"):
    """Follow the worst-case solution through ``n`` half turns.

    ``start="axis"`` starts at ``z = (1, 0)``; ``start="line"`` at the unit
    point ``(-dB, dK)/L`` of the line ``dK z1 + dB z2 = 0`` (``z2 < 0``).

    Returns
    -------
    list of (cone, growth, duration)
        One entry per visit of a cone: which cone, ``|z_exit|/|z_entry|`` and
        the time spent; a last entry with growth ``None`` if a cone traps the
        solution (it converges along a visible eigenvector instead of leaving).
    """
    dK, dB = K1 - K2, B1 - B2
    A = {1: _A(K1, B1), 2: _A(K2, B2)}
    lines = {"axis": lambda z: z[1], "line": lambda z: dK * z[0] + dB * z[1]}
    if start == "axis":
        z = np.array([1.0, 0.0])
    else:
        z = np.array([-dB, dK]) / math.hypot(dK, dB)
    on = start
    visits = []
    for _ in range(2 * n):
        # which cone lies ahead of z: probe a short step along the flow
        # (A1 z and A2 z agree on the line and have the same z2-sign on the axis)
        f = A[1] @ z
        probe = z + 1e-7 * f / np.linalg.norm(f) * np.linalg.norm(z)
        i = _cone(dK, dB, probe)
        K, B = (K1, B1) if i == 1 else (K2, B2)
        other = "line" if on == "axis" else "axis"
        g = lines[other]
        event = lambda t, y: g(y)  # noqa: E731
        event.terminal = True
        lam = np.roots([1.0, B, K])
        slowest = min(abs(l.real) for l in lam)
        if np.iscomplexobj(lam) and abs(lam[0].imag) > 0:
            horizon = 1.01 * math.pi / abs(lam[0].imag)  # the other line comes within half a period
        else:
            # real: leaving takes ln(1/rho)/(lb - la) with rho ~ the angle between the
            # eigenvector and the line (>= 1e-3 in the tests); after 60 slow time
            # constants a solution still inside has converged along the eigenvector
            horizon = 60.0 / slowest
        fastest = max(abs(l) for l in lam)
        sol = solve_ivp(lambda t, y: A[i] @ y, (0.0, horizon), z, method="DOP853",
                        rtol=rtol, atol=1e-300, events=event, first_step=1e-4 / fastest)
        if sol.status != 1 or sol.t_events[0].size == 0:
            visits.append((i, None, None))
            return visits
        z_new = sol.y_events[0][0]
        if not np.linalg.norm(z_new) > 1e-250 * np.linalg.norm(z):
            # the "crossing" is the origin itself: a solution trapped along an eigenvector decays
            # below the doubles (atol 1e-300) and the event function, 0 on both lines there,
            # fires at 0; it never reached the other line
            visits.append((i, None, None))
            return visits
        if other == "axis":
            z_new = np.array([z_new[0], 0.0])  # exactly on the line found
        visits.append((i, float(np.linalg.norm(z_new) / np.linalg.norm(z)), float(sol.t_events[0][0])))
        z = z_new / np.linalg.norm(z_new)
        on = other
    return visits
