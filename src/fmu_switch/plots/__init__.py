"""Every figure of fmu_switch, as :class:`matplotlib.figure.Figure` objects.

No module here selects a matplotlib backend or uses pyplot's figure registry:
in a notebook a returned figure shows with the notebook's backend, in a
script it is written with ``path=`` (atomically) and freed with the object.

* :mod:`~fmu_switch.plots.runs`: results as the paper's Figs. 2, 3 and 5;
* :mod:`~fmu_switch.plots.stability_map`: the stability map of a design;
* :mod:`~fmu_switch.plots.maps`: Fig. 1's phase portrait, sweep maps;
* :mod:`~fmu_switch.plots.rates`: the controller-rate study;
* :mod:`~fmu_switch.plots.wrist`: the wrist's early make-and-break map.
"""

from .maps import OutcomeCells, count_outcomes, outcome_cells, phase_portrait, plot_sweep_map
from .stability_map import LAMBDA_RANGE, plot_stability_map
from .rates import plot_rates
from .runs import plot_run, plot_runs, shade_contact
from .wrist import plot_early_losses

__all__ = ["plot_run", "plot_runs", "shade_contact", "plot_stability_map", "phase_portrait",
           "plot_sweep_map", "OutcomeCells", "outcome_cells", "count_outcomes", "plot_rates", "plot_early_losses",
           "LAMBDA_RANGE"]
