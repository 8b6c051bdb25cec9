"""Exact solution of the reference plants under a held (piecewise-constant) input.

The plants of the paper are piecewise linear: with the contact mode fixed,
the manipulator (1) against the wall (2), and the compliant wrist (15) with
(2) acting on the tip, are linear time-invariant systems
``dz/dt = A_m z + B u``.  With the input held over a step, the augmented
state ``w = [z; u]`` follows ``w(t + tau) = expm(Aug_m tau) w(t)`` exactly.
Contact is ``gap > 0`` (gap = ``x`` resp. ``x_t``); the mode changes where
the gap crosses zero, located by :func:`scipy.optimize.brentq` on the exact
flow.  Every step is sampled on a grid finer than the fastest eigenvalue
(from :func:`numpy.linalg.eigvals`), and an extremum of the gap between
samples is located and checked, so a grazing contact is not missed.

This module is independent of the C code in ``fmus/`` (it shares only the
equations) and serves as its reference in the tests.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

__all__ = ["Plant", "rigid_plant", "compliant_plant", "simulate_held",
           "FREE", "CONTACT"]

FREE, CONTACT = 0, 1


@dataclass(frozen=True)
class Plant:
    """A piecewise-linear plant: one ``(A, B)`` per mode and a gap index.

    Attributes
    ----------
    name : str
        Model name, equal to the FMU's.
    states : tuple of str
        State names in order, e.g. ``("x", "v")``.
    A : tuple of ndarray
        ``A[FREE]``, ``A[CONTACT]``, each ``(n, n)``.
    B : ndarray
        Input vector ``(n,)`` (the same in both modes).
    gap : int
        Index of the state whose sign decides contact (``gap > 0``).
    params : dict
        Parameter values in SI units.
    """

    name: str
    states: tuple
    A: tuple
    B: np.ndarray
    gap: int
    params: dict = field(default_factory=dict)

    def outputs(self, z, mode):
        """Output signals at states ``z`` (``(..., n)``) in modes ``mode``.

        Returns a dict with the states and ``F_e`` (and ``F_t`` for the
        compliant plant), evaluated exactly as (2) and (15c).
        """
        z = np.asarray(z, float)
        p = self.params
        out = {name: z[..., i] for i, name in enumerate(self.states)}
        g, dg = z[..., self.gap], z[..., self.gap + 1]
        out["F_e"] = np.where(np.asarray(mode) == CONTACT,
                              p["k_e"] * g + p["b_e"] * dg, 0.0)          # (2)
        if "x_t" in self.states:
            out["F_t"] = (p["k_t"] * (z[..., 0] - z[..., 2])
                          + p["b_t"] * (z[..., 1] - z[..., 3]))          # (15c)
        return out


def rigid_plant(M=1.0, b=0.0, k_e=1e6, b_e=10.0):
    """(1) with (2): states ``x, v``; contact for ``x > 0``."""
    free = np.array([[0.0, 1.0], [0.0, -b / M]])
    contact = np.array([[0.0, 1.0], [-k_e / M, -(b + b_e) / M]])
    return Plant("RigidContact", ("x", "v"), (free, contact),
                 np.array([0.0, 1.0 / M]), 0,
                 dict(M=M, b=b, k_e=k_e, b_e=b_e))


def compliant_plant(M=1.0, b=0.0, k_e=1e6, b_e=10.0, M_t=0.05, k_t=5e4, b_t=171.0):
    """(15) with (2) on the tip: states ``x, v, x_t, v_t``; contact for ``x_t > 0``."""
    def A(ke, be):
        return np.array([
            [0.0, 1.0, 0.0, 0.0],
            [-k_t / M, -(b + b_t) / M, k_t / M, b_t / M],                 # (15a)
            [0.0, 0.0, 0.0, 1.0],
            [k_t / M_t, b_t / M_t, -(k_t + ke) / M_t, -(b_t + be) / M_t],  # (15b)
        ])
    return Plant("CompliantContact", ("x", "v", "x_t", "v_t"),
                 (A(0.0, 0.0), A(k_e, b_e)), np.array([0.0, 1.0 / M, 0.0, 0.0]), 2,
                 dict(M=M, b=b, k_e=k_e, b_e=b_e, M_t=M_t, k_t=k_t, b_t=b_t))


def _wrong(g, mode):
    """True where the gap is on the side of the other mode (2)."""
    return (g > 0) if mode == FREE else (g <= 0)


class _Mode:
    """Augmented matrix of one mode and cached sample matrices for step h."""

    def __init__(self, plant, mode, h):
        n = len(plant.states)
        self.aug = np.zeros((n + 1, n + 1))
        self.aug[:n, :n] = plant.A[mode]
        self.aug[:n, n] = plant.B
        self.c = np.zeros(n + 1)
        self.c[plant.gap] = 1.0
        self.dc = self.c @ self.aug
        self.mode = mode
        rho = max(np.abs(np.linalg.eigvals(plant.A[mode])).max(), 1.0)
        self.ns = int(max(2, np.ceil(rho * h / 0.2)))
        self.h = h
        self.phi, self.G, self.DG = self._samples(h)

    def _samples(self, length):
        taus = np.linspace(0.0, length, self.ns + 1)
        E = np.array([expm(self.aug * t) for t in taus])
        return E[-1], self.c @ E, self.dc @ E        # (n+1, n+1), (ns+1, n+1) x2

    def gap(self, tau, w):
        return self.c @ expm(self.aug * tau) @ w

    def dgap(self, tau, w):
        return self.dc @ expm(self.aug * tau) @ w

    def first_exit(self, w, length):
        """Local time of the first mode change in (0, length], or None."""
        if length == self.h:
            G, DG = self.G, self.DG
        else:
            _, G, DG = self._samples(length)
        g, dg = G @ w, DG @ w
        taus = np.linspace(0.0, length, self.ns + 1)
        for j in range(1, self.ns + 1):
            lo, hi = taus[j - 1], taus[j]
            towards = dg[j - 1] > 0 > dg[j] if self.mode == FREE else dg[j - 1] < 0 < dg[j]
            if towards:                       # extremum towards the wall inside
                te = brentq(self.dgap, lo, hi, args=(w,), xtol=1e-300, rtol=8.9e-16)
                if _wrong(self.gap(te, w), self.mode):
                    return self._root(w, lo, te)
            if _wrong(g[j], self.mode):
                return self._root(w, lo, hi)
        return None

    def _root(self, w, lo, hi):
        f = lambda t: self.gap(t, w)  # noqa: E731
        if f(lo) == 0.0 and self.mode == FREE:
            lo = np.nextafter(lo, hi)
        tau = brentq(f, lo, hi, xtol=1e-300, rtol=8.9e-16)
        # take the point just past the crossing, as (2) assigns it
        while not _wrong(f(tau), self.mode) and tau < hi:
            tau = np.nextafter(tau, hi)
        return tau


def simulate_held(plant, z0, u, h, t0=0.0):
    """Exact response to the input ``u[k]`` held over ``[t_k, t_k + h)``.

    Parameters
    ----------
    plant : Plant
        From :func:`rigid_plant` or :func:`compliant_plant`.
    z0 : array_like
        Initial state, ``len(plant.states)``.
    u : array_like
        Held input values, one per step.
    h : float
        Step length in s; ``t_k = t0 + k h``.
    t0 : float
        Start time in s.

    Returns
    -------
    dict
        ``time`` (``len(u) + 1``), one array per state and output
        (``x, v, F_e, ...``), ``mode`` (0 free, 1 contact) and ``crossings``
        (list of ``(time, new_mode)``).
    """
    u = np.asarray(u, float)
    n = len(plant.states)
    modes = {FREE: _Mode(plant, FREE, h), CONTACT: _Mode(plant, CONTACT, h)}
    z = np.asarray(z0, float).copy()
    g0 = z[plant.gap]
    if g0 > 0:
        m = CONTACT
    elif g0 < 0:
        m = FREE
    else:  # on the wall: the direction of the free motion decides
        w = np.append(z, u[0] if len(u) else 0.0)
        d1 = modes[FREE].dc @ w
        d2 = modes[FREE].dc @ modes[FREE].aug @ w
        m = CONTACT if (d1 > 0 or (d1 == 0 and d2 > 0)) else FREE
    Z = np.empty((len(u) + 1, n))
    mode = np.empty(len(u) + 1, int)
    Z[0], mode[0] = z, m
    crossings = []
    for k, uk in enumerate(u):
        w = np.append(z, uk)
        tloc = 0.0
        while True:
            md = modes[m]
            rest = h - tloc
            tau = md.first_exit(w, rest if tloc else h)
            if tau is None:
                w = (md.phi if tloc == 0.0 else expm(md.aug * rest)) @ w
                break
            w = expm(md.aug * tau) @ w
            tloc += tau
            m = 1 - m
            crossings.append((t0 + k * h + tloc, m))
            if h - tloc <= 4 * np.finfo(float).eps * (abs(t0 + k * h) + h):
                break
        z = w[:n]
        Z[k + 1], mode[k + 1] = z, m
    out = {"time": t0 + h * np.arange(len(u) + 1)}
    out.update(plant.outputs(Z, mode))
    out["mode"] = mode
    out["crossings"] = crossings
    return out
