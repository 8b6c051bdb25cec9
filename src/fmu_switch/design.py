"""Design with Theorem 1: one-parameter bounds, stability maps, phase portrait.

* :func:`design`: the smallest (or largest) value of one parameter for which
  the design is certified with margin: ``Λ < target`` (Theorem 1 ii) or a
  visible eigenvector with a stable eigenvalue (Theorem 1 i, no bouncing).
  A log-spaced scan brackets the boundary, :func:`scipy.optimize.brentq` on
  ``log Λ - log target`` over ``log p`` refines it.
* :func:`stability_map`: ``Λ`` over a log grid of two parameters, as a
  DataFrame, a CSV and a PNG with the ``Λ = target`` contour and the
  visible-eigenvector regions hatched.
* :func:`phase_portrait`: the worst-case system (10) with its cones and
  switching lines, as Fig. 1 of the paper.

All of it evaluates :func:`fmu_switch.stability.theorem1` (closed forms) on
``K_i, B_i`` of :func:`fmu_switch.modes.mode_gains`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.linalg import expm
from scipy.optimize import brentq

from .errors import AnalysisError, ParameterError
from .modes import mode_gains
from .params import PARAMETER_NAMES, Scenario, Wrist, load_scenario
from .stability import Theorem1, theorem1

__all__ = [
    "DESIGN_PARAMETERS",
    "UNITS",
    "DesignResult",
    "design",
    "parse_axis",
    "StabilityMap",
    "stability_map",
    "phase_portrait",
]

#: parameters that enter K_i, B_i of (8a)-(8b), (18), (20); M_a, M_t and the
#: wall estimates do not (M_a and ke_hat, be_hat only enter w_i).
DESIGN_PARAMETERS = ("M", "b", "k_e", "b_e", "k_p", "k_d", "k_f", "b_f", "k_t", "b_t")

#: SI units of the design parameters
UNITS = {"M": "kg", "b": "N s/m", "k_e": "N/m", "b_e": "N s/m", "k_p": "N/m",
         "k_d": "N s/m", "k_f": "-", "b_f": "N s/m", "k_t": "N/m", "b_t": "N s/m"}

_CLIP = 50.0  # |log Λ| used for "certified by a visible eigenvector" / "not applicable"


def _check_name(name: str) -> str:
    if name not in DESIGN_PARAMETERS:
        allowed = "one of " + ", ".join(DESIGN_PARAMETERS)
        if name in PARAMETER_NAMES:
            allowed += f" (`{name}` does not enter K1, B1, K2, B2)"
        raise ParameterError(name, name, allowed)
    return name


def _check_target(target) -> float:
    try:
        t = float(target)
    except (TypeError, ValueError):
        raise ParameterError("target", target, "a finite number > 0 and <= 1") from None
    if not (math.isfinite(t) and 0 < t <= 1):
        raise ParameterError("target", target, "a finite number > 0 and <= 1")
    return t


def _check_range(name: str, lo, hi) -> tuple[float, float]:
    allowed = "0 < LO < HI, finite (log-spaced range)"
    try:
        lo_f, hi_f = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ParameterError(name, f"{lo}:{hi}", allowed) from None
    if not (math.isfinite(lo_f) and math.isfinite(hi_f) and 0 < lo_f < hi_f):
        raise ParameterError(name, f"{lo}:{hi}", allowed)
    return lo_f, hi_f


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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``parameter``, ``value``, ``Lambda``, ...)."""
        return {"parameter": self.parameter, "value": self.value, "Lambda": self.Lambda,
                "side": self.side, "condition": self.condition, "target": self.target,
                "range": [self.lo, self.hi], "at_range_limit": self.at_range_limit,
                "limit": self.limit, "scenario": self.scenario}

    def report(self) -> str:
        """One readable paragraph."""
        unit = UNITS.get(self.parameter, "")
        cmp = ">" if self.side == "above" else "<"
        lam = "" if self.Lambda is None else f" (Lambda = {self.Lambda:.6g} there)"
        text = (f"{self.scenario}: certified for {self.parameter} {cmp} {self.value:.6g} {unit}"
                f"{lam}; condition {self.condition} holds on that side, target Lambda < "
                f"{self.target:g}.")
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


def design(scenario_or_name: Scenario | str, vary: str, target: float = 1.0, *,
           overrides: Mapping[str, Any] | None = None, lo: float | None = None,
           hi: float | None = None, largest: bool = False,
           points_per_decade: int = 25) -> DesignResult:
    """Smallest (or largest) value of one parameter that certifies the design.

    Parameters
    ----------
    scenario_or_name : Scenario or str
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

    Returns
    -------
    DesignResult

    Raises
    ------
    ParameterError
        Unknown parameter, bad target or range.
    AnalysisError
        If no value in the range certifies the design.

    Examples
    --------
    >>> from fmu_switch.design import design
    >>> r = design("paper-fig5", "b_t")
    >>> r.side, round(r.value, 1)
    ('above', 160.4)
    """
    name = _check_name(vary)
    target = _check_target(target)
    scenario = load_scenario(scenario_or_name, overrides)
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
    return DesignResult(name, float(value), side, lam, cond, target, lo, hi, bool(at_limit),
                        scenario.name, limit)


def parse_axis(text: str) -> tuple[str, float, float]:
    """Parse ``NAME:LO:HI`` as given to ``map --x/--y``.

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
    lo_f, hi_f = _check_range(name, lo, hi)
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
    png, csv : Path or None
        Files written.
    """

    data: pd.DataFrame = field(repr=False)
    x: tuple
    y: tuple
    target: float
    png: Path | None = None
    csv: Path | None = None


def stability_map(scenario_or_name: Scenario | str, x: tuple | str, y: tuple | str, *,
                  overrides: Mapping[str, Any] | None = None, n: int | tuple = 61,
                  target: float = 1.0, out: str | Path | None = None) -> StabilityMap:
    """Map ``Λ`` over two parameters on log grids.

    Parameters
    ----------
    scenario_or_name : Scenario or str
        The design.
    x, y : (name, lo, hi) or str
        Axes, as tuples or ``"NAME:LO:HI"`` strings; names from
        :data:`DESIGN_PARAMETERS`, ``0 < lo < hi``.
    overrides : mapping, optional
        Parameter overrides applied first.
    n : int or (int, int)
        Grid points per axis (>= 2).
    target : float
        Level of the contour drawn (``0 < target <= 1``).
    out : str or Path, optional
        PNG file to write; the CSV goes beside it (same stem, ``.csv``).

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
        if int(v) != v or v < 2:
            raise ParameterError(label, v, "an integer >= 2")
    nx, ny = int(nx), int(ny)
    scenario = load_scenario(scenario_or_name, overrides)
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
    png = csv = None
    if out is not None:
        png = Path(out)
        csv = png.with_suffix(".csv")
        df.to_csv(csv, index=False)
        _plot_map(df, ax, xs, ys, target, scenario, png)
    return StabilityMap(df, tuple(ax[0]), tuple(ax[1]), target, png, csv)


def _plot_map(df, ax, xs, ys, target, scenario, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (xn, _, _), (yn, _, _) = ax
    lam = df["Lambda"].to_numpy().reshape(len(ys), len(xs))
    vis = df["visible"].to_numpy(dtype=float).reshape(len(ys), len(xs))
    fig, axes = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        loglam = np.log10(lam)
    finite = loglam[np.isfinite(loglam)]
    vmax = max(abs(finite).max(), 0.5) if finite.size else 1.0
    mesh = axes.pcolormesh(xs, ys, loglam, shading="nearest", cmap="RdBu_r",
                           vmin=-vmax, vmax=vmax)
    fig.colorbar(mesh, ax=axes, label=r"$\log_{10}\Lambda$ (Theorem 1 ii)")
    if np.nanmin(loglam) < math.log10(target) < np.nanmax(loglam):
        cs = axes.contour(xs, ys, loglam, levels=[math.log10(target)], colors="k", linewidths=1.5)
        axes.clabel(cs, fmt={cs.levels[0]: rf"$\Lambda={target:g}$"})
    if vis.any():
        axes.contourf(xs, ys, vis, levels=[0.5, 1.5], colors="none", hatches=["//"])
        axes.contour(xs, ys, vis, levels=[0.5], colors="g", linewidths=1.0)
        axes.plot([], [], color="g", label="visible eigenvector (hatched)")
    p = scenario.parameters()
    px, py = p.get(xn), p.get(yn)
    if px and py and xs[0] <= px <= xs[-1] and ys[0] <= py <= ys[-1]:
        axes.plot(px, py, "k*", ms=10, label=scenario.name)
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel(f"{xn} [{UNITS[xn]}]")
    axes.set_ylabel(f"{yn} [{UNITS[yn]}]")
    axes.set_title(f"{scenario.name}: worst-case growth per half turn")
    if axes.get_legend_handles_labels()[0]:
        axes.legend(loc="best", fontsize="small")
    fig.savefig(png, dpi=120)
    plt.close(fig)


def _segment(A: np.ndarray, z0: np.ndarray, t_end: float, n: int = 200) -> np.ndarray:
    t = np.linspace(0.0, t_end, n)
    return (expm(t[:, None, None] * A[None]) @ z0)


def phase_portrait(scenario_or_name: Scenario | str | tuple, out: str | Path, *,
                   overrides: Mapping[str, Any] | None = None, half_turns: int = 4) -> Path:
    """Phase portrait of the worst-case system (10), as Fig. 1.

    The cones ``S1`` (free motion, blue) and ``S2`` (contact, orange), the
    switching lines ``z2 = 0`` and ``ΔK z1 + ΔB z2 = 0``, the real
    eigenvectors (solid if visible, dotted if not) and a worst-case solution
    from ``z = (1, 0)``. Because ``|z|`` changes by orders of magnitude per
    cone, the plot uses ``(z1, z2/ω̄)`` with ``ω̄ = (K1 K2)^{1/4}`` and a
    logarithmic radius; both maps send rays to rays, so cones and lines are
    drawn faithfully.

    Parameters
    ----------
    scenario_or_name : Scenario, str or (K1, B1, K2, B2)
        The design, or the gains directly.
    out : str or Path
        PNG file to write.
    overrides : mapping, optional
        Parameter overrides.
    half_turns : int
        Number of half revolutions of the solution drawn.

    Returns
    -------
    Path
        The PNG written.

    Raises
    ------
    AnalysisError
        If ``K2 <= K1``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if isinstance(scenario_or_name, (tuple, list)):
        gains, title = tuple(map(float, scenario_or_name)), "worst-case system"
    else:
        s = load_scenario(scenario_or_name, overrides)
        gains, title = mode_gains(s).as_tuple(), s.name
    t1 = theorem1(*gains)
    wc = t1.system
    wbar = (wc.K1 * wc.K2) ** 0.25
    T = np.diag([1.0, 1.0 / wbar])

    # trajectory: exact flows per cone, crossing times from the numerical return map
    pieces = []
    z = np.array([1.0, 0.0])
    from .stability import _first_crossing  # the same exact-flow crossing search
    for _ in range(half_turns):
        for i, normal in ((2, wc.line_normal), (1, np.array([0.0, 1.0]))):
            A = wc.A(i)
            c = _first_crossing(A, z, normal)
            if c is None:  # trapped along a visible eigenvector
                K, B = wc.gains(i)
                pieces.append(_segment(A, z, 20.0 / (B / 2.0 - math.sqrt(max(B * B / 4 - K, 0)))))
                break
            pieces.append(_segment(A, z, c[0]))
            z = c[1]
        else:
            continue
        break
    traj = np.concatenate(pieces) @ T.T
    r = np.linalg.norm(traj, axis=1)
    r_min = max(r.min(), 1e-300)

    def radial(p):
        rr = np.linalg.norm(p, axis=-1, keepdims=True)
        return p / np.where(rr == 0, 1, rr) * (np.log10(np.maximum(rr, r_min) / r_min) + 1.0)

    pts = radial(traj)
    R = float(np.abs(pts).max()) * 1.1
    fig, axes = plt.subplots(figsize=(5.5, 5.5), constrained_layout=True)
    g = np.linspace(-R, R, 401)
    GX, GY = np.meshgrid(g, g)
    cone = wc.cone(np.stack([GX, GY * wbar], axis=-1))  # back to z coordinates for Lemma 1
    axes.contourf(GX, GY, cone, levels=[0.5, 1.5, 2.5], colors=["#cfe2f3", "#fce5cd"])
    axes.axhline(0.0, color="k", lw=1)
    d = np.array([wc.dB, -wc.dK]) / wc.L  # direction of ℓ
    d = T @ d
    d = d / np.linalg.norm(d) * R * 1.5
    axes.plot([-d[0], d[0]], [-d[1], d[1]], "k--", lw=1, label=r"$\Delta K z_1+\Delta B z_2=0$")
    for e in t1.eigenvectors:
        v = T @ e.vector
        v = v / np.linalg.norm(v) * R * 1.5
        axes.plot([-v[0], v[0]], [-v[1], v[1]], "-" if e.visible else ":",
                  color="tab:blue" if e.mode == 1 else "tab:orange", lw=2,
                  label=f"eigenvector of A{e.mode}, λ={e.eigenvalue:.3g}"
                        + (" (visible)" if e.visible else ""))
    axes.plot(pts[:, 0], pts[:, 1], "k", lw=1.2, label="worst-case solution")
    axes.plot(pts[0, 0], pts[0, 1], "ko")
    axes.set_xlim(-R, R)
    axes.set_ylim(-R, R)
    axes.set_aspect("equal")
    axes.set_xlabel(r"$z_1$ (log radius)")
    axes.set_ylabel(r"$z_2/\bar\omega$ (log radius)")
    lam = "undefined" if t1.Lambda is None else f"{t1.Lambda:.4g}"
    axes.set_title(f"{title}: S1 blue, S2 orange; Λ = {lam}, {t1.condition}")
    axes.legend(loc="lower left", fontsize="x-small")
    out = Path(out)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
