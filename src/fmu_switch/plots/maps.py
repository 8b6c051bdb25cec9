"""Figures of the analysis: stability maps, Fig. 1's phase portrait, sweep maps.

Each function returns a :class:`matplotlib.figure.Figure` (and writes it
when given a path).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy.linalg import expm

from ..interface import PARAMETER_UNITS
from ..modes import mode_gains
from ..params import Scenario, load_scenario
from ..stability import DESIGN_PARAMETERS, stability_map, theorem1
from ..stability.return_map import first_crossing
from ..status import FAILED, RunStatus
from ._figure import finish, new_figure

__all__ = ["OutcomeCells", "outcome_cells", "count_outcomes", "phase_portrait", "plot_sweep_map"]

def _segment(A: np.ndarray, z0: np.ndarray, t_end: float, n: int = 200) -> np.ndarray:
    t = np.linspace(0.0, t_end, n)
    return (expm(t[:, None, None] * A[None]) @ z0)


def phase_portrait(scenario: Scenario | str | tuple, path=None, *,
                   overrides: Mapping[str, Any] | None = None, half_turns: int = 4):
    """Phase portrait of the worst-case system (10), as Fig. 1.

    The cones ``S1`` (free motion, blue) and ``S2`` (contact, orange), the
    switching lines ``z2 = 0`` and ``ΔK z1 + ΔB z2 = 0``, the real
    eigenvectors (solid if visible, dotted if not) and a worst-case solution
    from ``z = (1, 0)``. Because ``|z|`` changes by orders of magnitude per
    cone, the plot uses ``(z1, z2/ω̄)`` with ``ω̄ = (K1 K2)^{1/4}`` (both in
    metres) and a logarithmic radius ``1 + log10(|z|/|z|_min)``; both maps send
    rays to rays, so cones and lines are drawn faithfully.

    Parameters
    ----------
    scenario : Scenario, str or (K1, B1, K2, B2)
        The design, or the gains directly.
    path : str or Path, optional
        Also write the figure there (PNG, 120 dpi).
    overrides : mapping, optional
        Parameter overrides.
    half_turns : int
        Number of half revolutions of the solution drawn.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AnalysisError
        If ``K2 <= K1``.
    """
    if isinstance(scenario, (tuple, list)):
        gains, title = tuple(map(float, scenario)), "worst-case system"
    else:
        s = load_scenario(scenario, overrides=overrides)
        gains, title = mode_gains(s).as_tuple(), s.name
    t1 = theorem1(*gains)
    wc = t1.system
    wbar = (wc.K1 * wc.K2) ** 0.25
    T = np.diag([1.0, 1.0 / wbar])

    # trajectory: exact flows per cone, crossing times from the numerical return map
    pieces = []
    z = np.array([1.0, 0.0])
    for _ in range(half_turns):
        for i, normal in ((2, wc.line_normal), (1, np.array([0.0, 1.0]))):
            A = wc.A(i)
            c = first_crossing(A, z, normal)
            if c is None:  # trapped along a visible eigenvector
                K, B = wc.gains(i)
                pieces.append(_segment(A, z, 20.0 / (B / 2.0 - math.sqrt(max(B * B / 4 - K, 0)))))
                break
            pieces.append(_segment(A, z, c[0]))
            z = c[1]
        else:
            continue
        break
    traj = np.concatenate(pieces) @ T.T
    r = np.linalg.norm(traj, axis=1)
    r_min = max(r.min(), 1e-300)

    def radial(p):
        rr = np.linalg.norm(p, axis=-1, keepdims=True)
        return p / np.where(rr == 0, 1, rr) * (np.log10(np.maximum(rr, r_min) / r_min) + 1.0)

    pts = radial(traj)
    R = float(np.abs(pts).max()) * 1.1
    fig = new_figure((5.8, 6.0))
    axes = fig.subplots()
    g = np.linspace(-R, R, 401)
    GX, GY = np.meshgrid(g, g)
    cone = wc.cone(np.stack([GX, GY * wbar], axis=-1))  # back to z coordinates for Lemma 1
    axes.contourf(GX, GY, cone, levels=[0.5, 1.5, 2.5], colors=["#cfe2f3", "#fce5cd"])
    axes.axhline(0.0, color="k", lw=1)
    d = np.array([wc.dB, -wc.dK]) / wc.L  # direction of ℓ
    d = T @ d
    d = d / np.linalg.norm(d) * R * 1.5
    axes.plot([-d[0], d[0]], [-d[1], d[1]], "k--", lw=1, label=r"$\Delta K z_1+\Delta B z_2=0$")
    for e in t1.eigenvectors:
        v = T @ e.vector
        v = v / np.linalg.norm(v) * R * 1.5
        axes.plot([-v[0], v[0]], [-v[1], v[1]], "-" if e.visible else ":",
                  color="tab:blue" if e.mode == 1 else "tab:orange", lw=2,
                  label=f"eigenvector of A{e.mode}, λ={e.eigenvalue:.3g}"
                        + (" (visible)" if e.visible else ""))
    axes.plot(pts[:, 0], pts[:, 1], "k", lw=1.2, label="worst-case solution")
    axes.plot(pts[0, 0], pts[0, 1], "ko")
    axes.set_xlim(-R, R)
    axes.set_ylim(-R, R)
    axes.set_aspect("equal")
    axes.set_xlabel(r"$z_1 = x_d - x$ [m] (direction; radius log-scaled)")
    axes.set_ylabel(r"$z_2/\bar\omega = (\dot x_d - \dot x)/\bar\omega$ [m] (direction; radius log-scaled)")
    axes.text(0.99, 0.01, rf"radius $= 1 + \log_{{10}}(|z|/|z|_{{min}})$, $\bar\omega = (K_1K_2)^{{1/4}}$"
              rf" = {wbar:.4g} rad/s", transform=axes.transAxes, ha="right", va="bottom", fontsize="x-small")
    lam = "undefined" if t1.Lambda is None else f"{t1.Lambda:.4g}"
    axes.set_title(f"{title}: S1 blue, S2 orange; Λ = {lam}, {t1.condition}")
    axes.legend(loc="lower left", fontsize="x-small")
    return finish(fig, path, dpi=120)


@dataclass(frozen=True)
class OutcomeCells:
    """A large sweep's runs counted on a grid of cells of the map plane (instead of one marker a run).

    Attributes
    ----------
    x_edges, y_edges : numpy.ndarray
        Cell edges along each axis (geometric on a log axis).
    counts : numpy.ndarray
        ``(3, len(x_edges) - 1, len(y_edges) - 1)`` runs per cell: no bouncing,
        persistent bouncing, failed.
    log : (bool, bool)
        Whether each axis is drawn logarithmic.
    """

    x_edges: np.ndarray
    y_edges: np.ndarray
    counts: np.ndarray
    log: tuple


def outcome_cells(x_range, y_range, n: int = 200) -> OutcomeCells:
    """Empty cells over ``x_range`` x ``y_range``, to count runs into with :func:`count_outcomes`.

    Parameters
    ----------
    x_range, y_range : (float, float)
        The axes' value ranges; an axis is logarithmic when positive and wider
        than a factor 5 (as the scatter map draws it).
    n : int
        Cells per axis.
    """
    edges, log = [], []
    for lo, hi in (x_range, y_range):
        lg = lo > 0 and hi / lo > 5
        lo, hi = (lo, hi) if hi > lo else (lo - 0.5 * (abs(lo) or 1.0), hi + 0.5 * (abs(hi) or 1.0))
        edges.append(np.geomspace(lo, hi, n + 1) if lg else np.linspace(lo, hi, n + 1))
        log.append(lg)
    return OutcomeCells(edges[0], edges[1], np.zeros((3, n, n), dtype=np.int64), tuple(log))


def count_outcomes(cells: OutcomeCells, x, y, outcome) -> None:
    """Add runs to ``cells``: ``outcome`` 0 no bouncing, 1 bouncing, 2 failed (other values left out).

    Parameters
    ----------
    cells : OutcomeCells
        Counted in place.
    x, y : array_like
        The runs' values of the two axes.
    outcome : array_like of int
    """
    x, y, outcome = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(outcome)
    for k in range(3):
        sel = outcome == k
        if sel.any():
            h, _, _ = np.histogram2d(x[sel], y[sel], bins=(cells.x_edges, cells.y_edges))
            cells.counts[k] += h.astype(np.int64)


#: runs beyond which the map draws its markers rasterized and its legend in a fixed corner
_MANY_RUNS = 20_000


def plot_sweep_map(table, scenario: Scenario, axes: tuple[str, str], swept=(), path=None,
                   n_map: int = 121, failed_statuses=FAILED, cells: OutcomeCells | None = None):
    """A sweep's runs on the (x, y) plane over the certified region and the ``Λ = 1`` contour.

    Parameters
    ----------
    table : pandas.DataFrame or None
        The sweep's runs (:func:`fmu_switch.load_table`), with the two axes,
        ``status`` and ``bouncing``; one marker a run. None with ``cells``.
    scenario : Scenario
        The sweep's base scenario (values of the parameters not on the axes).
    axes : (str, str)
        The parameters on x and y.
    swept : sequence of str
        Every swept parameter (those not on the axes are named in the title).
    path : str or Path, optional
        Also write the figure there (PNG, 120 dpi).
    n_map : int
        Grid points per axis of the Theorem 1 field.
    failed_statuses : sequence of str
        Run statuses drawn as failed runs.
    cells : OutcomeCells, optional
        The runs counted per cell (a large sweep's report): each cell is drawn
        by its fraction of bouncing runs, grey where every run failed.

    Returns
    -------
    (matplotlib.figure.Figure, str or None)
        The figure, and a note when the ``Λ`` field cannot be drawn (the runs
        are still plotted).
    """
    xn, yn = axes
    fig = new_figure((7.0, 5.2))
    ax = fig.subplots()
    if cells is not None:
        log = list(cells.log)
        lims = [(cells.x_edges[0], cells.x_edges[-1]), (cells.y_edges[0], cells.y_edges[-1])]
    else:
        xs, ys = table[xn].astype(float), table[yn].astype(float)
        log = [v.min() > 0 and v.max() / v.min() > 5 for v in (xs, ys)]
        lims = []
        for v, lg in zip((xs, ys), log):  # 4 % margin so that the edge runs show whole
            lo, hi = v.min(), v.max()
            if lg:
                f = (hi / lo) ** 0.04
                lims.append((lo / f, hi * f))
            else:
                d = 0.04 * (hi - lo) or 0.04 * abs(hi) or 1.0
                lims.append((lo - d, hi + d))
    note = None
    title = f"{scenario.name}: simulated bouncing vs Theorem 1"
    if xn in DESIGN_PARAMETERS and yn in DESIGN_PARAMETERS and lims[0][0] > 0 and lims[1][0] > 0:
        sm = stability_map(scenario, (xn, *lims[0]), (yn, *lims[1]), n=n_map)
        gx, gy = np.geomspace(*lims[0], n_map), np.geomspace(*lims[1], n_map)
        lam = sm.data["Lambda"].to_numpy(dtype=float).reshape(n_map, n_map)
        guas = sm.data["guas"].to_numpy(dtype=float).reshape(n_map, n_map)
        if guas.any() and cells is not None:   # over the cells: hatched, with its edge
            ax.contourf(gx, gy, guas, levels=[0.5, 1.5], colors="none", hatches=["//"], zorder=3)
            ax.contour(gx, gy, guas, levels=[0.5], colors="tab:green", linewidths=1.5, zorder=3)
            ax.fill_between([], [], facecolor="none", edgecolor="tab:green", hatch="//",
                            label="certified by Theorem 1")
        elif guas.any():
            ax.contourf(gx, gy, guas, levels=[0.5, 1.5], colors=["#d9ead3"])
            ax.fill_between([], [], color="#d9ead3", label="certified by Theorem 1")
        with np.errstate(invalid="ignore", divide="ignore"):
            ll = np.log(lam)
        if np.isfinite(ll).any() and np.nanmin(ll) < 0 < np.nanmax(ll):
            ax.contour(gx, gy, ll, levels=[0.0], colors="k", linewidths=1.8, zorder=4)
            ax.plot([], [], "k-", label=r"$\Lambda = 1$ (Theorem 1 ii)")
        others = [n for n in swept if n not in (xn, yn)]
        if others:
            title += f"\n(Λ at the base values of {', '.join(others)})"
    else:
        note = f"no Λ contour: {xn} and {yn} must both be positive Theorem 1 parameters"
    many = cells is not None or len(table) > _MANY_RUNS
    if cells is not None:
        _draw_cells(ax, cells)
    else:
        st = table["status"]
        groups = [
            ((st == RunStatus.OK) & (table["bouncing"] == False), dict(marker="o", s=14, c="tab:blue",  # noqa: E712
                                                                label="simulated: no bouncing")),
            ((st == RunStatus.OK) & (table["bouncing"] == True), dict(marker="x", s=24, c="tab:red",  # noqa: E712
                                                               label="simulated: persistent bouncing")),
            (st.isin([str(s) for s in failed_statuses]), dict(marker="^", s=22, c="0.4", label="failed run")),
        ]
        for sel, kw in groups:
            if sel.any():     # many markers as one raster image
                ax.scatter(xs[sel], ys[sel], linewidths=1.0, rasterized=many, **kw)
    for lg, setter in zip(log, (ax.set_xscale, ax.set_yscale)):
        if lg:
            setter("log")
    ax.set_xlim(*lims[0])
    ax.set_ylim(*lims[1])
    ax.set_xlabel(f"{xn} [{PARAMETER_UNITS.get(xn, '-')}]")
    ax.set_ylabel(f"{yn} [{PARAMETER_UNITS.get(yn, '-')}]")
    ax.set_title(title, fontsize="small")
    # "best" tests every marker against each candidate place: 20 s for 1e6 runs
    ax.legend(loc="upper right" if many else "best", fontsize="x-small", framealpha=0.9)
    return finish(fig, path, dpi=120), note


def _draw_cells(ax, cells: OutcomeCells) -> None:
    """Each cell with runs by its fraction of bouncing runs (blue none .. red all), grey where all failed."""
    from matplotlib.colors import LinearSegmentedColormap
    from matplotlib.patches import Patch
    ok = cells.counts[0] + cells.counts[1]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(ok > 0, cells.counts[1] / ok, np.nan)
    cmap = LinearSegmentedColormap.from_list("bounce", ["#9ecae1", "#de2d26"])
    ax.pcolormesh(cells.x_edges, cells.y_edges, np.ma.masked_invalid(frac).T, cmap=cmap, vmin=0.0, vmax=1.0,
                  shading="flat", antialiased=False, rasterized=True, zorder=1)
    failed_only = np.where((ok == 0) & (cells.counts[2] > 0), 1.0, np.nan)
    if np.isfinite(failed_only).any():
        ax.pcolormesh(cells.x_edges, cells.y_edges, np.ma.masked_invalid(failed_only).T, cmap="Greys",
                      vmin=0.0, vmax=2.5, shading="flat", antialiased=False, rasterized=True, zorder=1)
        ax.add_artist(ax.legend(handles=[Patch(color="0.4", label="failed runs")], loc="lower left",
                                fontsize="x-small"))
    n = len(cells.x_edges) - 1
    ax.fill_between([], [], color="#9ecae1", label=f"simulated: no bouncing ({n} x {n} cells)")
    ax.fill_between([], [], color="#de2d26", label="simulated: all runs of the cell bouncing")
