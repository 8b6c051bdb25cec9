"""Design tools on Theorem 1: one-parameter bounds (at a point or for a box) and stability maps.

Both run :func:`~fmu_switch.stability.theorem1` (four numbers, no
python-control) many times:

* :func:`design`: the smallest (or largest) value of one parameter for which
  the design is certified with margin: ``Λ < target`` (Theorem 1 ii) or a
  visible eigenvector with a stable eigenvalue (Theorem 1 i, no bouncing).
  A log-spaced scan brackets the boundary, :func:`scipy.optimize.brentq` on
  ``log Λ - log target`` over ``log p`` refines it.
* :func:`design` with ``box=``: the smallest (or largest) value certified for
  *every* point of a box of the other parameters, with the certificate of
  :func:`~fmu_switch.stability.certify` (a :class:`BoxDesignResult`).
* :func:`stability_map`: ``Λ`` over a log grid of two parameters, as a
  DataFrame (and a CSV); :meth:`StabilityMap.plot` draws it with the
  ``Λ = target`` contour and the visible-eigenvector regions hatched.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from ..errors import AnalysisError, ParameterError
from ..interface import PARAMETER_UNITS
from ..modes import mode_gains
from ..params import PARAMETER_NAMES, Scenario, Wrist, check_number, load_scenario, parse_number
from .box import BOX_PARAMETERS, MAX_BOXES, BoxCertificate, _half, certify, certify_cells, check_box
from .theorem import Theorem1, theorem1

__all__ = ["DESIGN_PARAMETERS", "UNITS", "MAX_MAP_POINTS", "DesignResult", "BoxDesignResult", "design",
           "parse_axis",
           "StabilityMap", "stability_map"]


#: parameters that enter K_i, B_i of (8a)-(8b), (18), (20); M_a, M_t and the
#: wall estimates do not (M_a and ke_hat, be_hat only enter w_i). The same as a box may span.
DESIGN_PARAMETERS = BOX_PARAMETERS

#: SI units of the design parameters
UNITS = {name: PARAMETER_UNITS[name] for name in DESIGN_PARAMETERS}

_CLIP = 50.0  # |log Λ| used for "certified by a visible eigenvector" / "not applicable"


def _check_name(name: str) -> str:
    if name not in DESIGN_PARAMETERS:
        allowed = "one of " + ", ".join(DESIGN_PARAMETERS)
        if name in PARAMETER_NAMES:
            allowed += f" (`{name}` does not enter K1, B1, K2, B2)"
        raise ParameterError(name, name, allowed)
    return name


def _check_target(target) -> float:
    return check_number("target", target, lo=0.0, hi=1.0)


def _check_range(name: str, lo, hi, shown: str | None = None) -> tuple[float, float]:
    """``0 < lo < hi``, both finite; the error shows ``shown`` (the user's text) or ``lo:hi``."""
    try:
        lo_f = check_number(name, lo, lo=0.0)
        return lo_f, check_number(name, hi, lo=lo_f)
    except ParameterError:
        raise ParameterError(name, shown or f"{lo}:{hi}", "0 < LO < HI, finite (log-spaced range)") from None


def _certificate(scenario: Scenario, name: str, value: float) -> Theorem1 | None:
    """Theorem 1 with one parameter replaced; None if Lemma 1 does not apply."""
    s = scenario.with_overrides({name: value})
    try:
        return theorem1(*mode_gains(s).as_tuple())
    except AnalysisError:
        return None


def _margin(t: Theorem1 | None, target: float) -> float:
    """``log(Λ/target)`` without a visible eigenvector, ``-_CLIP`` with one,
    ``+_CLIP`` where Lemma 1 does not apply (K2 <= K1)."""
    if t is None:
        return _CLIP
    if t.visible:  # Theorem 1 i
        return -_CLIP
    return max(min(math.log(t.Lambda / target), _CLIP), -_CLIP)


@dataclass(frozen=True)
class DesignResult:
    """The bound found by :func:`design`.

    Attributes
    ----------
    parameter : str
        The varied parameter.
    value : float
        The bound: the design is certified (with margin ``target``) just
        on the ``side`` of it.
    side : str
        ``"above"`` (smallest certified value) or ``"below"`` (largest).
    Lambda : float or None
        ``Λ`` at ``value`` (equal to ``target`` at a Λ boundary, None at a
        visibility boundary).
    condition : str
        Theorem 1 condition that holds just inside the certified side.
    target : float
    lo, hi : float
        The searched range.
    at_range_limit : bool
        True when the certified set reaches the end of the range, so the true
        bound lies outside it.
    scenario : str
    limit : str
        What sets the bound: ``"Lambda"`` (``Λ = target``), ``"visibility"``
        (an eigenvector becomes visible), ``"applicability"`` (beyond it
        ``K2 <= K1`` and Theorem 1 does not apply, so nothing is certified
        there) or ``"range"`` (``at_range_limit``).
    """

    parameter: str
    value: float
    side: str
    Lambda: float | None
    condition: str
    target: float
    lo: float
    hi: float
    at_range_limit: bool
    scenario: str
    limit: str = "Lambda"
    other_end: float | None = None
    more: bool = False

    @property
    def interval(self) -> tuple[float, float]:
        """The certified interval found, ``(low, high)`` (a range end where it reaches one)."""
        if self.side == "above":
            return (self.value, self.hi if self.other_end is None else self.other_end)
        return (self.lo if self.other_end is None else self.other_end, self.value)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``parameter``, ``value``, ``Lambda``, ``interval``, ...)."""
        return {"parameter": self.parameter, "value": self.value, "Lambda": self.Lambda,
                "side": self.side, "condition": self.condition, "target": self.target,
                "range": [self.lo, self.hi], "at_range_limit": self.at_range_limit,
                "limit": self.limit, "scenario": self.scenario,
                "interval": list(self.interval), "bounded_on_both_sides": self.other_end is not None,
                "more_certified_ranges": self.more}

    def report(self) -> str:
        """One readable paragraph."""
        unit = UNITS.get(self.parameter, "")
        cmp = ">" if self.side == "above" else "<"
        lam = "" if self.Lambda is None else f" (Lambda = {self.Lambda:.6g} there)"
        if self.other_end is None:
            where = f"{self.parameter} {cmp} {self.value:.6g} {unit}"
        else:
            a, b = self.interval
            where = f"{a:.6g} < {self.parameter} < {b:.6g} {unit}"
        text = (f"{self.scenario}: certified for {where}{lam}; condition {self.condition} holds "
                f"on that side, target Lambda < {self.target:g}.")
        if self.other_end is not None:
            end = "Above" if self.side == "above" else "Below"
            text += (f" {end} {self.other_end:.6g} the design is not certified"
                     + (" (further out some values are certified again)." if self.more else "."))
        if self.limit == "applicability":
            where = "Below" if self.side == "above" else "Above"
            text += (f" {where} {self.value:.6g} K2 <= K1, where Lemma 1 and Theorem 1 do not "
                     f"apply: the bound is the end of the theory, not a Lambda boundary.")
        elif self.limit == "visibility":
            text += " The bound is where an eigenvector becomes visible (Theorem 1 i)."
        if self.at_range_limit:
            text += (f" The certified set reaches the end of the searched range "
                     f"[{self.lo:g}, {self.hi:g}]; the true bound lies beyond it.")
        return text


def design(scenario: Scenario | str, vary: str, target: float = 1.0, *,
           overrides: Mapping[str, Any] | None = None, lo: float | None = None,
           hi: float | None = None, largest: bool = False,
           points_per_decade: int = 25, box: Mapping[str, Any] | None = None,
           max_boxes: int = MAX_BOXES) -> "DesignResult | BoxDesignResult":
    """Smallest (or largest) value of one parameter that certifies the design.

    With ``box``, the value must certify every point of the box of the other
    parameters (:func:`~fmu_switch.stability.certify`): see :class:`BoxDesignResult`.

    Parameters
    ----------
    scenario : Scenario or str
        The design; ``"paper-fig5"`` etc. or a TOML path.
    vary : str
        One of :data:`DESIGN_PARAMETERS` (``"b_t"``, ``"b_f"``, ...).
    target : float
        Required ``Λ < target``, ``0 < target <= 1``. A visible eigenvector
        with a stable eigenvalue (Theorem 1 i) always counts as certified.
    overrides : mapping, optional
        Other parameter overrides applied first.
    lo, hi : float, optional
        Search range (``0 < lo < hi``); default the current value times
        ``1e-4`` and ``1e4`` (``[1e-3, 1e6]`` when it is 0).
    largest : bool
        Find the largest certified value instead of the smallest.
    points_per_decade : int
        Density of the bracketing scan.
    box : mapping, optional
        ``{"k_e": (1e5, 1e7), ...}``: ranges of other parameters the value must
        certify all of (``vary`` not among them).
    max_boxes : int
        Sub-box budget of each :func:`~fmu_switch.stability.certify` call (with ``box``).

    Returns
    -------
    DesignResult or BoxDesignResult
        The latter with ``box``.

    Raises
    ------
    ParameterError
        Unknown parameter, bad target or range.
    AnalysisError
        If no value in the range certifies the design.

    Examples
    --------
    >>> from fmu_switch.stability import design
    >>> r = design("paper-fig5", "b_t")
    >>> r.side, round(r.value, 1)
    ('above', 163.8)
    """
    name = _check_name(vary)
    target = _check_target(target)
    scenario = load_scenario(scenario, overrides=overrides)
    if box is not None:
        return _design_for_box(scenario, name, target, box, lo=lo, hi=hi, largest=largest,
                               points_per_decade=points_per_decade, max_boxes=max_boxes)
    current = scenario.parameters().get(name)
    if current is None and name in ("k_t", "b_t"):
        current = getattr(Wrist(), name)  # the default wrist with_overrides would add
    if lo is None or hi is None:
        c = float(current or 0.0)
        d_lo, d_hi = (c * 1e-4, c * 1e4) if c > 0 else (1e-3, 1e6)
        lo = d_lo if lo is None else lo
        hi = d_hi if hi is None else hi
    lo, hi = _check_range(name, lo, hi)
    n = max(int(math.ceil(math.log10(hi / lo) * points_per_decade)) + 1, 3)
    grid = np.geomspace(lo, hi, n)
    certs = [_certificate(scenario, name, p) for p in grid]
    margins = np.array([_margin(t, target) for t in certs])
    ok = margins < 0
    if not ok.any():
        lams = [t.Lambda for t in certs if t is not None and t.Lambda is not None]
        span = (f"; Lambda ranges over [{min(lams):.4g}, {max(lams):.4g}]" if lams else "")
        raise AnalysisError(
            f"no value of `{name}` in [{lo:g}, {hi:g}] gives Lambda < {target:g} or a visible "
            f"eigenvector{span}; widen the range or change another parameter")
    f = lambda logp: _margin(_certificate(scenario, name, math.exp(logp)), target)  # noqa: E731
    idx = np.nonzero(ok)[0]
    if not largest:
        k = int(idx[0])
        at_limit = k == 0
        if at_limit:
            value, inside = lo, lo
        else:
            value = math.exp(brentq(f, math.log(grid[k - 1]), math.log(grid[k]), xtol=1e-13))
            inside = grid[k]
        side = "above"
    else:
        k = int(idx[-1])
        at_limit = k == n - 1
        if at_limit:
            value, inside = hi, hi
        else:
            value = math.exp(brentq(f, math.log(grid[k]), math.log(grid[k + 1]), xtol=1e-13))
            inside = grid[k]
        side = "below"
    at_value = _certificate(scenario, name, value)
    lam = None if at_value is None or at_value.visible else at_value.Lambda
    if at_limit:
        limit = "range"
    else:
        outside = certs[k - 1] if not largest else certs[k + 1]
        if outside is None:
            limit = "applicability"  # K2 <= K1 beyond: Lemma 1 does not apply there
        elif certs[k].visible and not (at_value is not None and not at_value.visible
                                       and at_value.Lambda is not None
                                       and abs(math.log(at_value.Lambda / target)) < 1e-6):
            limit = "visibility"
        else:
            limit = "Lambda"
    t_in = _certificate(scenario, name, float(np.nextafter(value, inside)) if not at_limit else value)
    cond = t_in.condition if t_in is not None else "none"
    if cond == "none":  # exactly on the boundary: take the scan point inside
        cond = certs[k].condition
    # The certified run that starts at the bound need not reach the end of the
    # range (Lambda can rise again): find where it ends, so that the result
    # never claims certified values that are not.
    other_end, more = None, False
    if not largest:
        gaps = np.nonzero(~ok[k:])[0]
        if gaps.size:
            j = k + int(gaps[0])
            other_end = math.exp(brentq(f, math.log(grid[j - 1]), math.log(grid[j]), xtol=1e-13))
            more = bool(ok[j:].any())
    else:
        gaps = np.nonzero(~ok[:k + 1])[0]
        if gaps.size:
            j = int(gaps[-1])
            other_end = math.exp(brentq(f, math.log(grid[j]), math.log(grid[j + 1]), xtol=1e-13))
            more = bool(ok[:j].any())
    return DesignResult(name, float(value), side, lam, cond, target, lo, hi, bool(at_limit),
                        scenario.name, limit, other_end, more)


@dataclass(frozen=True)
class BoxDesignResult:
    """The bound :func:`design` finds for a whole box of the other parameters.

    Attributes
    ----------
    answer : str
        ``"certified"``: ``value`` is proved to certify every point of the box
        (``certificate``); ``"undecided"``: the certificate at ``value`` ran out of budget.
    parameter : str
    value : float
        The value certified for the whole box, just beyond ``limit_value``.
    side : str
        ``"above"`` (smallest certified value) or ``"below"`` (largest).
    limit_value : float
        The bound of ``parameter`` at the point ``limit_point`` of the box
        (:func:`design` there): on the other side of it that point is not
        certified, so no value beyond ``limit_value`` certifies the box.
    limit_point : dict
        The box's parameters at that point.
    certificate : BoxCertificate
        :func:`~fmu_switch.stability.certify` of the box with ``parameter = value``.
    iterations : int
        Certificates tried (each failure gives a point whose own bound moves ``value``).
    target : float
    scenario : str
    box : dict
    """

    answer: str
    parameter: str
    value: float
    side: str
    limit_value: float
    limit_point: dict
    certificate: BoxCertificate = field(repr=False)
    iterations: int
    target: float
    scenario: str
    box: dict

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the certificate's own dict under ``certificate``)."""
        return {"answer": self.answer, "parameter": self.parameter, "value": self.value,
                "side": self.side, "limit_value": self.limit_value,
                "limit_point": dict(self.limit_point), "iterations": self.iterations,
                "target": self.target, "scenario": self.scenario,
                "box": {k: list(v) for k, v in self.box.items()},
                "certificate": self.certificate.to_dict()}

    def report(self) -> str:
        """One readable paragraph."""
        unit = UNITS.get(self.parameter, "")
        cmp = ">=" if self.side == "above" else "<="
        ranges = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}]" for k, (lo, hi) in self.box.items())
        at = ", ".join(f"{k} = {v:.6g}" for k, v in self.limit_point.items())
        if self.answer != "certified":
            return (f"{self.scenario}: UNDECIDED for {self.parameter} = {self.value:.6g} {unit} over "
                    f"{ranges}: the certificate ran out of sub-boxes "
                    f"({self.certificate.remaining_count} open); the point {at} needs "
                    f"{self.parameter} {'>' if self.side == 'above' else '<'} {self.limit_value:.6g}.")
        return (f"{self.scenario}: certified for {self.parameter} {cmp} {self.value:.6g} {unit} on the "
                f"whole box {ranges} (proved: Lambda <= {self.certificate.bound:.6g} < {self.target:g} "
                f"or a visible eigenvector, {self.certificate.boxes} sub-boxes). No value "
                f"{'below' if self.side == 'above' else 'above'} {self.limit_value:.6g} certifies "
                f"the box: the point {at} is not certified there.")


#: relative step beyond the worst point's own bound at which the box is certified
_BOX_STEP = 1e-4


def _design_for_box(scenario: Scenario, name: str, target: float, box, *, lo, hi, largest: bool,
                    points_per_decade: int, max_boxes: int) -> BoxDesignResult:
    """Adversarial search: the box's bound is the worst of its points' own bounds.

    Start from the worst corner or centre; certify the box just beyond it; a
    counterexample is a point whose own bound lies further out: move there and
    repeat. Each step is a rigorous certificate or a point that refutes one.
    """
    box = check_box(box)
    if name in box:
        raise ParameterError(name, box[name], f"a parameter outside the box (`{name}` is the one varied)")
    names = list(box)

    def own_bound(pt: Mapping[str, float]) -> DesignResult:
        try:
            return design(scenario.with_overrides(dict(pt)), name, target, lo=lo, hi=hi,
                          largest=largest, points_per_decade=points_per_decade)
        except AnalysisError as exc:
            at = ", ".join(f"{k} = {v:.6g}" for k, v in pt.items())
            raise AnalysisError(f"at {at} of the box: {exc}; so no value certifies the whole box") from None

    worse = (lambda a, b: a > b) if not largest else (lambda a, b: a < b)  # noqa: E731
    corners = itertools.product(*(sorted(set(box[n])) for n in names))
    candidates = [{n: _half(lo_, hi_) for n, (lo_, hi_) in box.items()}]   # the box's centre
    candidates += [dict(zip(names, c)) for c in itertools.islice(corners, 1024)]
    limit_pt, limit = None, None
    for pt in candidates:
        r = own_bound(pt)
        if limit is None or worse(r.value, limit):
            limit_pt, limit = pt, r.value
    step = _BOX_STEP
    for it in range(1, 61):
        value = limit * (1.0 + step) if not largest else limit * (1.0 - step)
        cert = certify(scenario, {**box, name: (value, value)}, target=target, max_boxes=max_boxes)
        if cert.answer != "not certified":
            return BoxDesignResult(cert.answer, name, value, "below" if largest else "above", limit,
                                   dict(limit_pt), cert, it, target, scenario.name, dict(box))
        pt = {n: cert.counterexample[n] for n in names}
        r = own_bound(pt)
        if worse(r.value, limit):
            limit_pt, limit = pt, r.value
        else:  # the point fails at `value` although its own bound is inside: step further out
            step *= 10.0
    raise AnalysisError(f"no certified value of `{name}` found for the box after 60 certificates "
                        f"(the last bound tried {value:.6g}); Theorem 1's certified set in `{name}` "
                        f"is not one interval over this box")


def parse_axis(text: str) -> tuple[str, float, float]:
    """Parse ``NAME:LO:HI`` as given to ``map --x/--y``.

    Parameters
    ----------
    text : str
        E.g. ``"b_t:10:1000"``.

    Returns
    -------
    (name, lo, hi) : tuple
        Name from :data:`DESIGN_PARAMETERS`, ``0 < lo < hi``.

    Raises
    ------
    ParameterError
        Wrong form, unknown name, non-numeric, non-finite or non-positive
        bounds, or ``LO >= HI``.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ParameterError(text, text, "the form NAME:LO:HI, e.g. b_t:10:1000")
    name, lo, hi = (p.strip() for p in parts)
    _check_name(name)
    try:
        lo_f, hi_f = parse_number(name, lo), parse_number(name, hi)
    except ParameterError:
        raise ParameterError(name, f"{lo}:{hi}", "0 < LO < HI, finite (log-spaced range)") from None
    lo_f, hi_f = _check_range(name, lo_f, hi_f, shown=f"{lo}:{hi}")
    return name, lo_f, hi_f


@dataclass(frozen=True)
class StabilityMap:
    """Λ over a grid of two parameters.

    Attributes
    ----------
    data : pandas.DataFrame
        One row per grid point: the two parameters, ``K1, B1, K2, B2``,
        ``Lambda, Lambda_1, Lambda_2`` (NaN where undefined), ``guas``,
        ``condition``, ``visible``, ``applicable`` (False where K2 <= K1).
    x, y : tuple
        ``(name, lo, hi)`` of each axis.
    target : float
        Level of the contour drawn.
    png, csv : Path or None
        Files written.
    scenario : Scenario or None
        The design mapped (its point is marked on the plot).
    cells : pandas.DataFrame or None
        With a ``box``: each grid cell certified for the whole box or not
        (:func:`~fmu_switch.stability.box.certify_cells`); its CSV is written
        beside the map's (``-box.csv``).
    box : dict or None
        The ranges of the other parameters.
    """

    data: pd.DataFrame = field(repr=False)
    x: tuple
    y: tuple
    target: float
    png: Path | None = None
    csv: Path | None = None
    scenario: Scenario | None = field(default=None, repr=False)
    cells: pd.DataFrame | None = field(default=None, repr=False)
    box: dict | None = None

    def plot(self, path: str | Path | None = None):
        """Draw the map (:func:`fmu_switch.plots.plot_stability_map`).

        Parameters
        ----------
        path : str or Path, optional
            Also write the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..plots.stability_map import plot_stability_map   # drawing only: no analysis behind it
        return plot_stability_map(self, path)


#: most grid points per axis of a stability map (a 1001 x 1001 map is a million Theorem 1 checks)
MAX_MAP_POINTS = 1001


def stability_map(scenario: Scenario | str, x: tuple | str, y: tuple | str, *,
                  overrides: Mapping[str, Any] | None = None, n: int | tuple = 61,
                  target: float = 1.0, out: str | Path | None = None,
                  box: Mapping[str, Any] | None = None, max_boxes: int = 300) -> StabilityMap:
    """Map ``Λ`` over two parameters on log grids.

    Parameters
    ----------
    scenario : Scenario or str
        The design.
    x, y : (name, lo, hi) or str
        Axes, as tuples or ``"NAME:LO:HI"`` strings; names from
        :data:`DESIGN_PARAMETERS`, ``0 < lo < hi``.
    overrides : mapping, optional
        Parameter overrides applied first.
    n : int or (int, int)
        Grid points per axis, 2 to :data:`MAX_MAP_POINTS`.
    target : float
        Level of the contour drawn (``0 < target <= 1``).
    out : str or Path, optional
        PNG file to write; the CSV goes beside it (same stem, ``.csv``).
    box : mapping, optional
        Ranges of other parameters: each cell of the grid is then certified for
        the whole box too (``cells``), and the plot shades those cells.
    max_boxes : int
        Sub-box budget of each cell's certificate (with ``box``).

    Returns
    -------
    StabilityMap

    Raises
    ------
    ParameterError
        Bad axis, grid size or target.
    """
    ax = [parse_axis(a) if isinstance(a, str) else (_check_name(a[0]), *_check_range(a[0], a[1], a[2]))
          for a in (x, y)]
    if ax[0][0] == ax[1][0]:
        raise ParameterError("y", ax[1][0], f"a parameter other than the x axis `{ax[0][0]}`")
    target = _check_target(target)
    nx, ny = (n, n) if np.isscalar(n) else n
    for label, v in (("n", nx), ("n", ny)):
        # a million grid points take minutes and gigabytes: refuse more
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 2 <= v <= MAX_MAP_POINTS:
            raise ParameterError(label, v, f"an integer from 2 to {MAX_MAP_POINTS} (grid points per axis)")
    nx, ny = int(nx), int(ny)
    scenario = load_scenario(scenario, overrides=overrides)
    xs = np.geomspace(ax[0][1], ax[0][2], nx)
    ys = np.geomspace(ax[1][1], ax[1][2], ny)
    rows = []
    for yv in ys:
        for xv in xs:
            s = scenario.with_overrides({ax[0][0]: xv, ax[1][0]: yv})
            g = mode_gains(s)
            row = {ax[0][0]: xv, ax[1][0]: yv, "K1": g.K1, "B1": g.B1, "K2": g.K2, "B2": g.B2}
            try:
                t = theorem1(*g.as_tuple())
            except AnalysisError:
                row.update(Lambda=np.nan, Lambda_1=np.nan, Lambda_2=np.nan, guas=False,
                           condition="none", visible=False, applicable=False)
            else:
                nan = lambda v: np.nan if v is None else v  # noqa: E731
                row.update(Lambda=nan(t.Lambda), Lambda_1=nan(t.Lambda_1),
                           Lambda_2=nan(t.Lambda_2), guas=t.guas, condition=t.condition,
                           visible=t.visible, applicable=True)
            rows.append(row)
    df = pd.DataFrame(rows)
    df.attrs["units"] = {ax[0][0]: UNITS[ax[0][0]], ax[1][0]: UNITS[ax[1][0]],
                         "K1": "1/s^2", "K2": "1/s^2", "B1": "1/s", "B2": "1/s", "Lambda": "-"}
    df.attrs["scenario"] = scenario.name
    cells = None
    if box is not None:
        cells = certify_cells(scenario, ax[0][0], xs, ax[1][0], ys, box, target=target,
                              max_boxes=max_boxes)
        box = cells.attrs["box"]
    result = StabilityMap(df, tuple(ax[0]), tuple(ax[1]), target, scenario=scenario, cells=cells,
                          box=box)
    if out is None:
        return result
    from ..results import write_csv
    png = Path(out)
    csv = write_csv(df, png.with_suffix(".csv"))
    if cells is not None:
        write_csv(cells, png.with_name(png.stem + "-box.csv"))
    result.plot(png)
    return dataclasses.replace(result, png=png, csv=csv)
