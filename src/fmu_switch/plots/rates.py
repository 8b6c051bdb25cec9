"""Figures of the reproduction beyond the paper's: the controller-rate study."""

from __future__ import annotations

from ._figure import finish, new_figure

__all__ = ["plot_rates"]


def plot_rates(df, path=None):
    """The rate study: force tracking and contact losses against the controller rate.

    Parameters
    ----------
    df : pandas.DataFrame
        ``rates.csv`` of :func:`fmu_switch.reproduce`: columns ``run``,
        ``measurement`` (ideal, realistic), ``rate_Hz``, ``force_rms_settled``,
        ``contact_losses``.
    path : str or Path, optional
        Also write the figure there (PNG, 150 dpi).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure((9.6, 3.8))
    axes = fig.subplots(1, 2)
    for i, run_name in enumerate(sorted(df["run"].unique())):
        for meas, ls in (("ideal", "-"), ("realistic", "--")):
            d = df[(df["run"] == run_name) & (df["measurement"] == meas)]
            axes[0].loglog(d["rate_Hz"], d["force_rms_settled"], ls, marker="o", ms=3, color=f"C{i}",
                           label=f"{run_name}, {meas}")
            axes[1].semilogx(d["rate_Hz"], d["contact_losses"], ls, marker="o", ms=3, color=f"C{i}")
    axes[0].set_xlabel("controller rate [Hz]")
    axes[0].set_ylabel("RMS(F_e - F_d) after 20 ms [N]")
    axes[1].set_xlabel("controller rate [Hz]")
    axes[1].set_ylabel("contact losses")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, which="both", lw=0.3)
    return finish(fig, path)
