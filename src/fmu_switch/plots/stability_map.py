"""The stability map of a design: Λ over two parameters (:func:`fmu_switch.stability_map`).

Drawing only: it reads the map's data and needs nothing of the analysis, so
:class:`~fmu_switch.stability.StabilityMap` draws itself through this module
without the analysis importing the rest of :mod:`fmu_switch.plots` (whose
sweep maps and phase portraits compute with :mod:`fmu_switch.stability`).
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import PARAMETER_UNITS
from ._figure import finish, new_figure

__all__ = ["plot_stability_map", "LAMBDA_RANGE"]

#: the range of Λ the colour scale resolves; beyond it the colour saturates
LAMBDA_RANGE = (0.1, 10.0)


def plot_stability_map(result, path=None):
    """Draw a :class:`~fmu_switch.stability.StabilityMap`: ``Λ`` on a log colour scale.

    The scale spans ``Λ`` from 0.1 to 10 (:data:`LAMBDA_RANGE`; beyond it the
    colour saturates): blue where the worst-case bouncing decays, red where it
    grows. The certified side (Theorem 1 i or ii) is shaded green, the
    ``Λ = target`` contour drawn, visible eigenvectors (no bouncing) hatched,
    and the scenario's own design marked.

    Parameters
    ----------
    result : StabilityMap
        From :func:`fmu_switch.stability_map`.
    path : str or Path, optional
        Also write the figure there (PNG, 120 dpi).

    Returns
    -------
    matplotlib.figure.Figure
    """
    df, (xn, *_), (yn, *_) = result.data, result.x, result.y
    xs = np.sort(df[xn].unique())
    ys = np.sort(df[yn].unique())
    shape = (len(ys), len(xs))
    lam = df["Lambda"].to_numpy(dtype=float).reshape(shape)
    vis = df["visible"].to_numpy(dtype=float).reshape(shape)
    guas = df["guas"].to_numpy(dtype=float).reshape(shape)
    fig = new_figure((6.6, 4.8))
    axes = fig.subplots()
    with np.errstate(divide="ignore", invalid="ignore"):
        loglam = np.log10(lam)
    lo, hi = (math.log10(v) for v in LAMBDA_RANGE)
    mesh = axes.pcolormesh(xs, ys, loglam, shading="nearest", cmap="RdBu_r", vmin=lo, vmax=hi)
    ticks = [-1, math.log10(0.3), 0, math.log10(3), 1]
    cbar = fig.colorbar(mesh, ax=axes, extend="both", ticks=ticks)
    cbar.ax.set_yticklabels(["0.1", "0.3", "1", "3", "10"])
    cbar.set_label(r"$\Lambda$: worst-case growth per half turn (Theorem 1 ii)")
    if guas.any():
        axes.contourf(xs, ys, guas, levels=[0.5, 1.5], colors=["#2ca02c"], alpha=0.25)
        axes.fill_between([], [], color="#2ca02c", alpha=0.25, label="certified (Theorem 1)")
    target = result.target
    if np.isfinite(loglam).any() and np.nanmin(loglam) < math.log10(target) < np.nanmax(loglam):
        cs = axes.contour(xs, ys, loglam, levels=[math.log10(target)], colors="k", linewidths=1.5)
        axes.clabel(cs, fmt={cs.levels[0]: rf"$\Lambda={target:g}$"})
    if vis.any():
        axes.contourf(xs, ys, vis, levels=[0.5, 1.5], colors="none", hatches=["//"])
        axes.contour(xs, ys, vis, levels=[0.5], colors="g", linewidths=1.0)
        axes.plot([], [], color="g", label="visible eigenvector, no bouncing (hatched)")
    cells = getattr(result, "cells", None)
    if cells is not None and len(cells):
        _shade_cells(axes, cells, xn, yn)
    sc = result.scenario
    if sc is not None:
        p = sc.parameters()
        px, py = p.get(xn), p.get(yn)
        if px and py and xs[0] <= px <= xs[-1] and ys[0] <= py <= ys[-1]:
            axes.plot(px, py, "k*", ms=10, label=sc.name)
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel(f"{xn} [{PARAMETER_UNITS[xn]}]")
    axes.set_ylabel(f"{yn} [{PARAMETER_UNITS[yn]}]")
    name = sc.name if sc is not None else df.attrs.get("scenario", "")
    title = f"{name}: Theorem 1 over {xn} and {yn}"
    if getattr(result, "box", None):
        title += "\nbox: " + ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in result.box.items())
    axes.set_title(title, fontsize="medium")
    if axes.get_legend_handles_labels()[0]:
        axes.legend(loc="best", fontsize="small")
    return finish(fig, path, dpi=120)


def _shade_cells(axes, cells, xn: str, yn: str) -> None:
    """The grid cells certified for the whole box (dense green hatch), undecided ones grey."""
    from matplotlib.patches import Rectangle
    styles = {"certified": dict(facecolor="#2ca02c", alpha=0.45, hatch="xx", edgecolor="#1a661a",
                                label="certified for the whole box (proved)"),
              "undecided": dict(facecolor="0.6", alpha=0.5, edgecolor="0.4", label="undecided (budget)")}
    for answer, style in styles.items():
        sel = cells[cells["answer"] == answer]
        first = True
        for r in sel.itertuples(index=False):
            d = r._asdict()
            x0, x1, y0, y1 = d[f"{xn}_lo"], d[f"{xn}_hi"], d[f"{yn}_lo"], d[f"{yn}_hi"]
            kw = dict(style)
            if not first:
                kw.pop("label")
            axes.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, linewidth=0.3, **kw))
            first = False
