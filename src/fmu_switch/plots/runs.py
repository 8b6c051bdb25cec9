"""Co-simulation results laid out as the paper's Figs. 2, 3 and 5.

Top: position x with the desired x_d; bottom: contact force F_e with the
desired F_d; the intended contact phase is shaded grey, as in the paper.
"""

from __future__ import annotations

import numpy as np

from ._figure import finish, new_figure

__all__ = ["plot_run", "plot_runs", "shade_contact"]


def shade_contact(ax, windows) -> None:
    """Shade the intended contact windows in grey.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    windows : list of (float, float)
        ``[(t_make, t_break), ...]`` [s].
    """
    for a, b in windows or []:
        ax.axvspan(a, b, color="0.85", zorder=0, lw=0)


def _panel(axes, df, label=None, color=None, refs=True):
    ax_x, ax_f = axes
    t = df["time"].to_numpy()
    ax_x.plot(t, df["x"] * 1e3, color=color or "C0", lw=1.0, label=label or "x")
    ax_f.plot(t, df["F_e"], color=color or "C0", lw=1.0, label=label or "F_e")
    if refs:
        ax_x.plot(t, df["x_d"] * 1e3, "k--", lw=0.8, label="x_d")
        # F_d is the desired contact force inside the contact windows only
        inside = np.zeros(len(t), dtype=bool)
        for a, b in df.attrs.get("contact_windows") or []:
            inside |= (t >= a) & (t < b)
        ax_f.plot(t, np.where(inside, df["F_d"], np.nan), "k--", lw=0.8, label="F_d")


def plot_run(df, path=None, title=None, force_limits=None):
    """Plot one co-simulation result as the paper's figures.

    Parameters
    ----------
    df : pandas.DataFrame
        A result of :func:`fmu_switch.simulate`.
    path : str or Path, optional
        Write the figure there (PNG, 150 dpi).
    title : str, optional
        Figure title; default the scenario name.
    force_limits : (float, float), optional
        y-limits of the force panel [N].

    Returns
    -------
    matplotlib.figure.Figure
    """
    return plot_runs({"": df}, path, force_limits=force_limits,
                     title=title or df.attrs.get("scenario", ""))


def plot_runs(runs: dict, path=None, force_limits=None, title=None):
    """Overlay several results (label -> DataFrame) in one figure of the same layout.

    Parameters
    ----------
    runs : dict
        Label -> result; the references and the shading come from the first.
    path : str or Path, optional
        Write the figure there (PNG, 150 dpi).
    force_limits : (float, float), optional
        y-limits of the force panel [N].
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure((6.4, 5.0))
    axes = fig.subplots(2, 1, sharex=True)
    first = True
    for i, (label, df) in enumerate(runs.items()):
        _panel(axes, df, label=label or None, color=f"C{i}", refs=first)
        if first:
            for ax in axes:
                shade_contact(ax, df.attrs.get("contact_windows"))
        first = False
    for ax in axes:
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", fontsize=8)
    axes[0].set_ylabel("x [mm]")
    axes[1].set_ylabel("F_e [N]")
    axes[1].set_xlabel("t [s]")
    if force_limits:
        axes[1].set_ylim(*force_limits)
    if title:
        axes[0].set_title(title)
    return finish(fig, path)
