"""Figures of the 7-DOF press, as Figure objects (no pyplot; see :mod:`fmu_switch.plots`).

:func:`plot_panda_press` is the planar arm's :func:`fmu_switch.arm.figures.plot_press`
(the 7-joint result has the same normal columns): the paper's Figs. 2/3 layout
with ``Lambda_n`` and ``M_a`` along the run below.
"""

from __future__ import annotations

from ..figures import plot_press
from .cosim import simulate_panda

__all__ = ["plot_panda_press"]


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
