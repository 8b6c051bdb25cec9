"""The planar arm's own figure: :func:`plot_arm_pose`, the arm and the wall at a few instants.

The figures of every arm (a press run, the certificate grid) are
:mod:`fmu_switch.arm.figures`.
"""

from __future__ import annotations

import numpy as np

from ...plots._figure import finish, new_figure
from ..model import ContactPlane
from .model import PlanarArm

__all__ = ["plot_arm_pose"]


def plot_arm_pose(arm: PlanarArm, wall: ContactPlane, run, times=(0.0, 0.1, 0.2), path=None):
    """The arm and the wall at a few instants of a run.

    Parameters
    ----------
    arm, wall : PlanarArm, ContactPlane
    run : pandas.DataFrame
        An arm result (``q1``, ``q2``).
    times : sequence of float
        Instants [s] (nearest samples).
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure((4.8, 4.8))
    ax = fig.subplots()
    t = run["time"].to_numpy()
    for i, ti in enumerate(times):
        k = int(np.argmin(np.abs(t - ti)))
        q1, q2 = run["q1"].iloc[k], run["q2"].iloc[k]
        elbow = arm.l1 * np.array([np.cos(q1), np.sin(q1)])
        tip = arm.position((q1, q2))
        ax.plot([0, elbow[0], tip[0]], [0, elbow[1], tip[1]], "-o", color=f"C{i}", lw=2, ms=4,
                label=f"t = {t[k]:.3g} s")
    n, tg = wall.n, wall.tangent
    c = wall.d_w * n
    reach = arm.l1 + arm.l2
    ends = np.array([c - reach * tg, c + reach * tg])
    ax.plot(ends[:, 0], ends[:, 1], "k-", lw=3, label="wall")
    ax.annotate("", xy=c + 0.1 * n, xytext=c, arrowprops=dict(arrowstyle="->"))
    ax.set_aspect("equal")
    ax.set_xlim(-0.2, reach + 0.2)
    ax.set_ylim(-reach, reach)
    ax.grid(True, lw=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return finish(fig, path)
