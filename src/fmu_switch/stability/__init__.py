"""Certificate of the switched closed loop: Lemma 1, Definition 2, Theorem 1.

One module per concept:

* :mod:`~fmu_switch.stability.theorem`: the worst-case system (10) of
  Lemma 1, visible eigenvectors (Definition 2), ``Λ_i`` in closed form
  (12)-(14), and Theorem 1's verdict on four numbers ``K1, B1, K2, B2``;
* :mod:`~fmu_switch.stability.return_map`: the same ``Λ_i`` measured on
  solutions (exact flows per cone, located crossings);
* :mod:`~fmu_switch.stability.analysis`: :func:`analyze`, a scenario's
  certificate with each mode as a python-control system;
* :mod:`~fmu_switch.stability.design`: :func:`design` (one-parameter bounds)
  and :func:`stability_map` (``Λ`` over two parameters);
* :mod:`~fmu_switch.stability.box`: :func:`certify`, Theorem 1 proved for
  every point of a box of parameters (on the outward-rounded arithmetic of
  :mod:`~fmu_switch.stability.intervals`).

The figures (maps, Fig. 1's phase portrait) are in :mod:`fmu_switch.plots`.
"""

from .analysis import StabilityResult, analyze
from .box import BOX_PARAMETERS, BoxCertificate, SubBox, certify, check_box, parse_box
from .box import MAX_BOXES as MAX_BOXES_DEFAULT
from .design import (DESIGN_PARAMETERS, MAX_MAP_POINTS, UNITS, BoxDesignResult, DesignResult, StabilityMap,
                     design, parse_axis, stability_map)
from .return_map import NumericalReturnMap, numerical_lambda
from .theorem import (CONDITIONS, Eigenvector, Theorem1, WorstCaseSystem, lambda_i, theorem1,
                      visible_eigenvectors, worst_case_system)

__all__ = [
    "WorstCaseSystem", "worst_case_system", "Eigenvector", "visible_eigenvectors", "lambda_i",
    "Theorem1", "theorem1", "CONDITIONS",
    "NumericalReturnMap", "numerical_lambda",
    "StabilityResult", "analyze",
    "DESIGN_PARAMETERS", "UNITS", "MAX_MAP_POINTS", "DesignResult", "BoxDesignResult", "design",
    "parse_axis",
    "StabilityMap", "stability_map",
    "BOX_PARAMETERS", "BoxCertificate", "SubBox", "certify", "check_box", "parse_box", "MAX_BOXES_DEFAULT",
]
