"""The wrist's early make-and-break map (:mod:`fmu_switch.wrist_transient`) as a figure."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ._figure import finish, new_figure

__all__ = ["plot_early_losses"]


def plot_early_losses(df: pd.DataFrame, path=None, *, model: str = "full", note: str | None = None):
    """Early tip losses over impact velocity x wrist damping, one panel per tip mass, wrist and wall.

    Each cell shows how often the contact point left the wall in the first 20 ms
    after the intended make; a dot marks the designs Theorem 1 certifies.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`fmu_switch.wrist_transient.early_losses_map` with the factors of
        ``WRIST_FACTORS`` (``impact_velocity, b_t, M_t, k_t, k_e, model``).
    path : str or Path, optional
        Also write the figure there (PNG).
    model : {"full", "reduced"}
        Which model's runs to draw.
    note : str, optional
        A line under the title (e.g. what the other factorial found).

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = df[df["model"] == model]
    panels = sorted(d.groupby(["M_t", "k_t", "k_e"]).groups)
    cols = 4
    rows = int(np.ceil(len(panels) / cols))
    fig = new_figure((3.1 * cols, 2.7 * rows + 0.8))
    axes = np.atleast_2d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False))
    vmax = max(1, int(d["early_losses"].max()))
    mesh = None
    for ax, key in zip(axes.flat, panels):
        p = d[(d["M_t"] == key[0]) & (d["k_t"] == key[1]) & (d["k_e"] == key[2])]
        table = p.pivot_table(index="b_t", columns="impact_velocity", values="early_losses")
        cert = p.pivot_table(index="b_t", columns="impact_velocity", values="certified")
        vs, bs = list(table.columns), list(table.index)
        mesh = ax.imshow(table.to_numpy(), origin="lower", cmap="Reds", vmin=0, vmax=vmax, aspect="auto")
        for i, b in enumerate(bs):
            for j, v in enumerate(vs):
                n = int(table.loc[b, v])
                ax.text(j, i, str(n), ha="center", va="center", fontsize=7,
                        color="white" if n > 0.6 * vmax else "black")
                if bool(cert.loc[b, v]):
                    ax.plot(j + 0.33, i - 0.28, "o", ms=3, color="#2ca02c")
        ax.set_xticks(range(len(vs)), [f"{v:g}" for v in vs], fontsize=7)
        ax.set_yticks(range(len(bs)), [f"{b:g}" for b in bs], fontsize=7)
        paper = key == (0.05, 5e4, 1e6)
        ax.set_title(f"M_t = {key[0]:g} kg, k_t = {key[1]:g}, k_e = {key[2]:g}"
                     + ("\n(the paper's wrist and wall)" if paper else ""), fontsize=7.5,
                     fontweight="bold" if paper else "normal")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("desired impact velocity [m/s]", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("b_t [N s/m]", fontsize=8)
    if mesh is not None:
        cbar = fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.8)
        cbar.set_label("tip losses in the first 20 ms", fontsize=8)
    title = f"paper-fig5 ({model} wrist model): early make-and-break; green dot: certified by Theorem 1"
    fig.suptitle(title + ("\n" + note if note else ""), fontsize=9)
    return finish(fig, path, dpi=130)
