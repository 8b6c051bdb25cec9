"""Figures of the 7-DOF press, as Figure objects (no pyplot; see :mod:`fmu_switch.plots`).

:func:`plot_panda_press` is every arm's :func:`fmu_switch.arm.figures.plot_press`
(the 7-joint result has the same normal columns): the paper's Figs. 2/3 layout
with ``Lambda_n`` and ``M_a`` along the run below.
"""

from __future__ import annotations

import numpy as np

from ..figures import plot_press
from .cosim import simulate_panda

__all__ = ["plot_panda_press", "plot_mujoco_comparison", "plot_panda_certificate"]


def plot_panda_press(b_f=(20.0, 36000.0), path=None, scenario: str = "panda-press", runs=None):
    """``panda-press`` at a small and a large ``b_f``, laid out as the paper's Figs. 2/3.

    Parameters
    ----------
    b_f : sequence of float
        One run per value (ignored when ``runs`` is given).
    path : str or Path, optional
        Write the figure there.
    scenario : str
    runs : dict, optional
        label -> result, already simulated.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if runs is None:
        runs = {f"b_f = {v:g} N s/m": simulate_panda(scenario, overrides={"b_f": v}) for v in b_f}
    return plot_press(runs, path, title=f"{scenario}: the Panda's normal (Lambda_n = 4.41 kg at contact)")


def plot_mujoco_comparison(runs: dict, path=None):
    """Ours against MuJoCo: ``F_e`` and ``x_n`` per ``b_f`` (columns), plants overlaid.

    Parameters
    ----------
    runs : dict
        ``(plant, b_f) -> result`` as filled by
        :func:`~fmu_switch.arm.panda.mujoco_check.comparison_table`.
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ...plots._figure import finish, new_figure
    from ...plots.runs import shade_contact
    gains = sorted({bf for _, bf in runs})
    plants = list(dict.fromkeys(p for p, _ in runs))
    fig = new_figure((4.2 * len(gains), 5.2))
    axes = fig.subplots(2, len(gains), sharex=True, squeeze=False)
    labels = {"ours": "ours: FMU, Kelvin-Voigt (2)", "default": "MuJoCo, default impedance",
              "minimal": "MuJoCo, impedance 1e-4"}
    for j, bf in enumerate(gains):
        ax_x, ax_f = axes[0, j], axes[1, j]
        for i, p in enumerate(plants):
            df = runs[(p, bf)]
            ax_x.plot(df["time"], df["x"] * 1e3, color=f"C{i}", lw=0.9, ls="-" if i == 0 else "--",
                      label=labels.get(p, p))
            ax_f.plot(df["time"], df["F_e"], color=f"C{i}", lw=0.9, ls="-" if i == 0 else "--")
        first = runs[(plants[0], bf)]
        for ax in (ax_x, ax_f):
            shade_contact(ax, first.attrs.get("contact_windows"))
            ax.grid(True, lw=0.3)
        t = first["time"]
        inside = np.zeros(len(t), dtype=bool)
        for a, b in first.attrs.get("contact_windows") or []:
            inside |= (t >= a).to_numpy() & (t < b).to_numpy()
        ax_f.plot(t, first["F_d"].where(inside), "k:", lw=0.8, label="F_d")
        ax_x.set_xlim(0.08, 0.27)
        ax_x.set_ylim(-0.6, 0.1)
        ax_x.set_title(f"b_f = {bf:g} N s/m")
        ax_f.set_xlabel("t [s]")
        if j == 0:
            ax_x.set_ylabel("x_n [mm]")
            ax_f.set_ylabel("F_e [N]")
            ax_x.legend(loc="lower right", fontsize=7)
    return finish(fig, path)


def plot_panda_certificate(grid, path=None, scenario: str = "panda-press"):
    """Theorem 1 with ``M = Lambda_n`` against the arm's bouncing over contact points and ``b_f``.

    Every arm's :func:`fmu_switch.arm.figures.plot_certificate_grid` with
    the scenario's gains and surface for the boundary line, its legend moved
    clear of the Panda's points.

    Parameters
    ----------
    grid : pandas.DataFrame
        :func:`~fmu_switch.arm.panda.analysis.configuration_grid`.
    path : str or Path, optional
    scenario : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ...plots._figure import finish
    from ..figures import plot_certificate_grid
    from ..scenario import load_arm_scenario
    one = load_arm_scenario(scenario).one_dof()
    fig = plot_certificate_grid(grid, one.controller, one.environment)
    ax = fig.axes[0]
    fig.set_size_inches(7.6, 4.2)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7)     # outside the points
    ax.set_title(f"{scenario}: Theorem 1 with M = Lambda_n", fontsize=10)
    return finish(fig, path)
