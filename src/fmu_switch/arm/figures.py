"""Figures of every arm's study, as Figure objects (no pyplot, see :mod:`fmu_switch.plots`).

* :func:`plot_press`: a run laid out as the paper's Figs. 2/3 (the normal's
  ``x_n`` and ``F_e``; :func:`fmu_switch.plots.plot_run` reads an arm's
  result unchanged), with a third panel of ``Lambda_n`` along the run;
* :func:`plot_certificate_grid`: Theorem 1 with ``M = Lambda_n`` against
  simulated bouncing over a configuration/gain grid, with the boundary
  ``b_f`` at which the certificate starts to hold.

These live with the arms (not in :mod:`fmu_switch.plots`) so that the arm
package stays one folder; they import from ``plots`` only its figure helpers.
Each arm's own figures: :mod:`fmu_switch.arm.planar.figures`,
:mod:`fmu_switch.arm.panda.figures`.
"""

from __future__ import annotations

import numpy as np

from ..params import Controller, Environment
from ..plots._figure import finish, new_figure
from ..plots.runs import shade_contact
from .analysis import certified_b_f

__all__ = ["plot_press", "plot_certificate_grid"]


def plot_press(runs, path=None, title=None):
    """The normal of one or several arm runs as the paper's figures, plus ``Lambda_n(t)``.

    Top: ``x_n`` with ``x_d``; middle: ``F_e`` with ``F_d``; the intended
    contact phase shaded grey (as :func:`fmu_switch.plots.plot_run`);
    bottom: the arm's ``Lambda_n`` and the controller's estimate ``M_a``.

    Parameters
    ----------
    runs : pandas.DataFrame or dict
        An arm result, or label -> result (references from the first).
    path : str or Path, optional
        Write the figure there.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    runs = runs if isinstance(runs, dict) else {"": runs}
    first = next(iter(runs.values()))
    fig = new_figure((6.4, 6.6))
    ax_x, ax_f, ax_l = fig.subplots(3, 1, sharex=True)
    t0 = first["time"].to_numpy()
    inside = np.zeros(len(t0), dtype=bool)
    for a, b in first.attrs.get("contact_windows") or []:
        inside |= (t0 >= a) & (t0 < b)
    for ax in (ax_x, ax_f, ax_l):
        shade_contact(ax, first.attrs.get("contact_windows"))
    for i, (label, df) in enumerate(runs.items()):
        t = df["time"].to_numpy()
        ax_x.plot(t, df["x"] * 1e3, color=f"C{i}", lw=1.0, label=label or "x_n")
        ax_f.plot(t, df["F_e"], color=f"C{i}", lw=1.0, label=label or "F_e")
        ax_l.plot(t, df["Lambda_n"], color=f"C{i}", lw=1.0, label=(label + " " if label else "") + "Lambda_n")
        ax_l.plot(t, df["M_a"], color=f"C{i}", lw=0.8, ls=":", label="M_a (estimate)")
    ax_x.plot(t0, first["x_d"] * 1e3, "k--", lw=0.8, label="x_d")
    ax_f.plot(t0, np.where(inside, first["F_d"], np.nan), "k--", lw=0.8, label="F_d")
    for ax, lab in ((ax_x, "x_n [mm]"), (ax_f, "F_e [N]"), (ax_l, "[kg]")):
        ax.set_ylabel(lab)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", fontsize=8)
    ax_l.set_xlabel("t [s]")
    fig.suptitle(title if title is not None else first.attrs.get("scenario", ""))
    return finish(fig, path)


def plot_certificate_grid(grid, controller: Controller | None = None,
                          environment: Environment | None = None, path=None):
    """Certified-or-not against simulated bouncing over contact points and gains.

    x axis: ``Lambda_n`` at the contact point; y axis: ``b_f`` (log). Filled
    markers are certified by Theorem 1, hollow ones are not; red ones bounced
    in the arm's simulation, blue ones did not. With ``controller`` and
    ``environment`` the line is :func:`~fmu_switch.arm.analysis.certified_b_f` over ``M = Lambda_n``.

    Parameters
    ----------
    grid : pandas.DataFrame
        An arm's ``configuration_grid`` with its runs (``Lambda_n, b_f, guas, bouncing``).
    controller, environment : optional
        The other gains and the wall, for the boundary line.
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure((5.6, 4.2))
    ax = fig.subplots()
    jitter = {}
    for _, r in grid.iterrows():
        key = (round(r["Lambda_n"], 6), r["b_f"])
        dy = 1.0 + 0.06 * jitter.get(key, 0)           # several gain sets at one point
        jitter[key] = jitter.get(key, 0) + 1
        color = "C3" if r["bouncing"] else "C0"
        ax.scatter(r["Lambda_n"], r["b_f"] * dy, s=40, marker="o",
                   facecolors=color if r["guas"] else "none", edgecolors=color, lw=1.2)
    if controller is not None and environment is not None:
        Ms = np.linspace(grid["Lambda_n"].min() * 0.9, grid["Lambda_n"].max() * 1.1, 12)
        ax.plot(Ms, [certified_b_f(M, controller, environment) for M in Ms], "k--", lw=0.8,
                label="Theorem 1 holds above")
    for lab, kw in (("certified, no bouncing", dict(facecolors="C0", edgecolors="C0")),
                    ("not certified, bouncing", dict(facecolors="none", edgecolors="C3")),
                    ("not certified, no bouncing", dict(facecolors="none", edgecolors="C0")),
                    ("certified, bouncing", dict(facecolors="C3", edgecolors="C3"))):
        ax.scatter([], [], s=40, lw=1.2, label=lab, **kw)
    ax.set_yscale("log")
    ax.set_xlabel("Lambda_n at the contact point [kg]")
    ax.set_ylabel("b_f [N s/m]")
    ax.grid(True, lw=0.3, which="both")
    ax.legend(loc="lower right", fontsize=7)
    return finish(fig, path)
