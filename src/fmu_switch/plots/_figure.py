"""How every figure of the package is made and written.

Figures are :class:`matplotlib.figure.Figure` objects made without pyplot:
library code never selects a backend nor keeps figures in pyplot's registry,
so a script or a worker pays no GUI and leaks no figures. A notebook shows a
returned figure as the value of its cell: Jupyter's inline backend knows
Figure objects once pyplot has been imported, and ``_repr_png_`` shows them
when it has not.
"""

from __future__ import annotations

import io

from matplotlib.figure import Figure

from ..results import save_figure

__all__ = ["new_figure", "finish", "ReportFigure"]


class ReportFigure(Figure):
    """A :class:`~matplotlib.figure.Figure` that IPython shows as a PNG without pyplot."""

    def _repr_png_(self) -> bytes:
        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=100)
        return buf.getvalue()


def new_figure(size: tuple[float, float]) -> Figure:
    """A new figure of ``size`` inches with constrained layout.

    Parameters
    ----------
    size : (float, float)
        Width and height [in].

    Returns
    -------
    ReportFigure
    """
    return ReportFigure(figsize=size, layout="constrained")


def finish(fig: Figure, path=None, dpi: int = 150) -> Figure:
    """Write ``fig`` to ``path`` when given (atomically), and return it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path, optional
        File to write (format from the suffix).
    dpi : int
        Resolution of raster formats.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig
