"""Theorem 1 for every contact configuration in a region of an arm's joint space.

Along the normal an arm is the paper's 1-DOF with ``M = Lambda_n(q)``
(:mod:`fmu_switch.arm.analysis`). For a region of joint angles (a box, each
joint in a range) :func:`certify_region` encloses the range of ``Lambda_n``
over it and certifies the 1-DOF box with ``M`` in that range (and any other
ranges the user gives) with :func:`fmu_switch.stability.certify`:

* planar arm: **rigorous**. ``Lambda_n = det M(q) / (J_n adj(M(q)) J_n^T)``
  in closed form,

  .. math:: \\det M = C(A - C) - B^2 \\cos^2 q_2, \\qquad
            J_n \\operatorname{adj}(M) J_n^T = C l_1^2 \\sin^2\\varphi + (A - C) l_2^2 \\sin^2\\psi
            - 2 B l_1 l_2 \\cos q_2 \\sin\\varphi \\sin\\psi,

  with ``φ = q1 - θ_n``, ``ψ = q1 + q2 - θ_n``, ``A = m1 lc1² + I1 + m2 l1² + C``,
  ``B = m2 l1 lc2``, ``C = m2 lc2² + I2``, enclosed by outward-rounded interval
  arithmetic (:mod:`fmu_switch.stability.intervals`) on sub-boxes until the
  enclosure is within ``rtol`` of the extremes found at points.
* Panda: **bounded by a stated method, not a proof**. ``Lambda_n`` (pinocchio)
  on a regular grid of the region, its gradient by central differences at each
  grid point; the range is widened by ``safety x max|∇Lambda_n| x r``, with ``r``
  the grid's covering radius. That is a bound if ``|∇Lambda_n|`` nowhere in the
  region exceeds ``safety`` times its largest sampled value (a Lipschitz
  assumption the result states).
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import AnalysisError, ParameterError
from ..stability import BoxCertificate, certify, check_box
from ..stability.intervals import Interval, cos_bounds, point, sin_bounds
from .model import ContactPlane
from .planar.model import ArmState, PlanarArm
from .planar.scenario import PlanarScenario
from .scenario import load_arm_scenario

__all__ = ["LambdaRange", "RegionCertificate", "lambda_n_range", "certify_region"]


@dataclass(frozen=True)
class LambdaRange:
    """The range of ``Lambda_n`` over a region of joint angles.

    Attributes
    ----------
    lo, hi : float
        The bound: ``lo <= Lambda_n(q) <= hi`` on the region [kg].
    seen_lo, seen_hi : float
        The smallest and largest ``Lambda_n`` at the points evaluated.
    rigorous : bool
        True for an interval enclosure (planar arm), False for the sampled
        bound with a Lipschitz margin (Panda).
    method : str
        How the bound was obtained, in words.
    evaluations : int
        Sub-boxes (planar) or grid points (Panda) evaluated.
    """

    lo: float
    hi: float
    seen_lo: float
    seen_hi: float
    rigorous: bool
    method: str
    evaluations: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"lo": self.lo, "hi": self.hi, "seen_lo": self.seen_lo, "seen_hi": self.seen_hi,
                "rigorous": self.rigorous, "method": self.method, "evaluations": self.evaluations}


@dataclass(frozen=True)
class RegionCertificate:
    """What :func:`certify_region` finds.

    Attributes
    ----------
    scenario : str
    joints : dict
        ``q1 -> (lo, hi)`` [rad]; joints not given stay at the contact configuration.
    Lambda_n : LambdaRange
    certificate : BoxCertificate
        Theorem 1 for the 1-DOF box with ``M`` in ``[Lambda_n.lo, Lambda_n.hi]``.
    """

    scenario: str
    joints: dict
    Lambda_n: LambdaRange
    certificate: BoxCertificate = field(repr=False)

    @property
    def answer(self) -> str:
        """The certificate's answer; ``"certified"`` on the Panda rests on the Lipschitz assumption."""
        return self.certificate.answer

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``answer``, ``joints``, ``Lambda_n``, ``certificate``."""
        return {"answer": self.answer, "scenario": self.scenario,
                "joints": {k: list(v) for k, v in self.joints.items()},
                "Lambda_n": self.Lambda_n.to_dict(), "rigorous": self.Lambda_n.rigorous,
                "certificate": self.certificate.to_dict()}

    def report(self) -> str:
        """A readable report."""
        r = self.Lambda_n
        joints = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}] rad" for k, (lo, hi) in self.joints.items())
        how = "enclosed (rigorous)" if r.rigorous else "bounded (sampled, Lipschitz margin: not a proof)"
        lines = [f"scenario {self.scenario}, contact configurations {joints}:",
                 f"  Lambda_n in [{r.lo:.6g}, {r.hi:.6g}] kg {how}; at the points evaluated "
                 f"[{r.seen_lo:.6g}, {r.seen_hi:.6g}] ({r.evaluations} evaluations)",
                 f"  method: {r.method}"]
        lines += ["  " + line for line in self.certificate.report().splitlines()]
        return "\n".join(lines)


# --------------------------------------------------------------------------
# the planar arm: Lambda_n enclosed
# --------------------------------------------------------------------------

def _planar_constants(arm: PlanarArm) -> tuple[Interval, Interval, Interval]:
    C = point(arm.m2) * arm.lc2 * arm.lc2 + arm.I2
    B = point(arm.m2) * arm.l1 * arm.lc2
    A = point(arm.m1) * arm.lc1 * arm.lc1 + arm.I1 + point(arm.m2) * arm.l1 * arm.l1 + C
    return A, B, C


def _lambda_n_interval(arm: PlanarArm, wall: ContactPlane, q1: Interval, q2: Interval) -> Interval | None:
    """Enclosure of ``Lambda_n`` over ``[q1] x [q2]`` (None: the box reaches a singularity)."""
    A, B, C = _planar_constants(arm)
    phi = q1 - wall.theta_n
    psi = q1 + q2 - wall.theta_n
    sp, ss, c2 = sin_bounds(phi), sin_bounds(psi), cos_bounds(q2)
    det = C * (A - C) - B.square() * c2.square()                     # det M(q)
    l1, l2 = arm.l1, arm.l2
    den = (C * (l1 * l1) * sp.square() + (A - C) * (l2 * l2) * ss.square()
           - 2.0 * B * (l1 * l2) * (c2 * (sp * ss)))                  # J_n adj(M) J_n^T
    if not den.lo > 0.0 or not det.lo > 0.0:
        return None
    return det / den


def _planar_range(arm: PlanarArm, wall: ContactPlane, joints: dict, rtol: float, max_boxes: int) -> LambdaRange:
    full = {"q1": joints["q1"], "q2": joints["q2"]}
    seen = [math.inf, -math.inf]        # the smallest and largest Lambda_n at points

    def at(q):
        with np.errstate(all="ignore"):
            v = float(ArmState.at(arm, wall, (q["q1"], q["q2"])).Lambda_n)
        if not math.isfinite(v) or v <= 0.0 or v > 1e12:
            raise AnalysisError(f"the region reaches a singular configuration (q1 = {q['q1']:.6g}, "
                                f"q2 = {q['q2']:.6g} rad: J_n M^-1 J_n^T = 0, Lambda_n unbounded)")
        seen[0], seen[1] = min(seen[0], v), max(seen[1], v)
        return v

    for c in itertools.product(*full.values()):
        at(dict(zip(full, c)))

    def excess(enc):      # how far the enclosure reaches beyond the extremes seen (inf: singular)
        if enc is None:
            return math.inf
        return max(enc.hi - seen[1] * (1 + rtol), seen[0] * (1 - rtol) - enc.lo)

    # the sub-box reaching furthest beyond the extremes seen is refined first; accepted
    # sub-boxes stay accepted, since the extremes seen only widen
    heap, done, n, tie = [], [], 0, itertools.count()

    def push(b):
        nonlocal n
        n += 1
        enc = _lambda_n_interval(arm, wall, Interval(*b["q1"]), Interval(*b["q2"]))
        at({k: 0.5 * (lo + hi) for k, (lo, hi) in b.items()})
        heapq.heappush(heap, (-excess(enc), next(tie), b, enc))

    push(full)
    while heap:
        _, _, b, enc = heapq.heappop(heap)
        if excess(enc) <= 0.0:
            done.append(enc)
            continue
        if n >= max_boxes:
            raise AnalysisError(f"Lambda_n over the region not enclosed within {rtol:g} after {n} "
                                f"sub-boxes; a smaller region or a larger rtol")
        k = max(b, key=lambda j: b[j][1] - b[j][0])
        lo, hi = b[k]
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            raise AnalysisError(f"Lambda_n cannot be enclosed near {b}: the sub-box cannot be split")
        push({**b, k: (lo, mid)})
        push({**b, k: (mid, hi)})
    return LambdaRange(min(e.lo for e in done), max(e.hi for e in done), seen[0], seen[1], True,
                       "closed form of Lambda_n = det M / (J_n adj(M) J_n^T), outward-rounded interval "
                       f"enclosure on sub-boxes until within {rtol:g} of the extremes at points", n)


# --------------------------------------------------------------------------
# the Panda: Lambda_n bounded by a grid and a Lipschitz margin
# --------------------------------------------------------------------------

def _panda_range(s, joints: dict, points: int, safety: float) -> LambdaRange:
    q_c = np.asarray(s.contact_joints(), dtype=float)
    names = list(joints)
    idx = [int(n[1:]) - 1 for n in names]
    axes = [np.linspace(lo, hi, points) if hi > lo else np.array([lo]) for lo, hi in joints.values()]
    spacing = [(hi - lo) / (points - 1) if hi > lo else 0.0 for lo, hi in joints.values()]
    radius = 0.5 * math.sqrt(sum(h * h for h in spacing))      # covering radius of the grid
    vals, grads = [], []
    for c in itertools.product(*axes):
        q = q_c.copy()
        q[idx] = c
        v = s.lambda_n(q)
        vals.append(v)
        g2 = 0.0
        for j, h in zip(idx, spacing):
            if h == 0.0:
                continue
            e = min(h, 1e-3) * 1e-2
            qp, qm = q.copy(), q.copy()
            qp[j] += e
            qm[j] -= e
            g2 += ((s.lambda_n(qp) - s.lambda_n(qm)) / (2 * e)) ** 2
        grads.append(math.sqrt(g2))
    lip = safety * max(grads)
    lo, hi = min(vals), max(vals)
    margin = lip * radius
    if not lo - margin > 0.0:
        raise AnalysisError(f"the sampled bound of Lambda_n reaches 0 (min {lo:.4g} kg, margin "
                            f"{margin:.4g} kg): a smaller region or more points per joint")
    return LambdaRange(float(lo - margin), float(hi + margin), float(lo), float(hi), False,
                       f"Lambda_n (pinocchio) on a {points}-point-per-joint grid, widened by "
                       f"{safety:g} x max|grad Lambda_n| ({max(grads):.4g} kg/rad, central differences) "
                       f"x the covering radius {radius:.4g} rad (a Lipschitz margin): a bound if "
                       f"|grad Lambda_n| <= {lip:.4g} kg/rad throughout the region", len(vals))


# --------------------------------------------------------------------------
# the certificate
# --------------------------------------------------------------------------

def _check_joints(joints: Mapping[str, Any], n_joints: int) -> dict[str, tuple[float, float]]:
    names = [f"q{i}" for i in range(1, n_joints + 1)]
    if not isinstance(joints, Mapping) or not joints:
        raise ParameterError("joints", joints, f"a non-empty mapping of joint ranges, names {', '.join(names)}")
    out = {}
    for name, rng in joints.items():
        if name not in names:
            raise ParameterError(name, rng, f"a joint of this arm: {', '.join(names)}")
        if isinstance(rng, (int, float)) and not isinstance(rng, bool):
            rng = (rng, rng)
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError):
            raise ParameterError(name, rng, "a pair (LO, HI) of joint angles [rad]") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ParameterError(name, rng, "finite joint angles [rad]")
        if lo > hi:
            raise ParameterError(name, rng, "LO <= HI (the lower bound first)")
        if hi - lo > 2 * math.pi:
            raise ParameterError(name, rng, "a range of at most 2 pi rad")
        out[name] = (lo, hi)
    return out


def lambda_n_range(scenario, joints: Mapping[str, Any], *, rtol: float = 1e-4, max_boxes: int = 100_000,
                   points: int = 5, safety: float = 2.0) -> LambdaRange:
    """The range of ``Lambda_n`` over a box of joint angles.

    Parameters
    ----------
    scenario : PlanarScenario, PandaScenario or str
        ``"planar-press"``, ``"panda-press"`` or a scenario object.
    joints : mapping
        ``{"q1": (lo, hi), "q2": (lo, hi)}`` [rad]; joints not given stay at the
        contact configuration (the Panda's seven are ``q1`` .. ``q7``).
    rtol : float
        Planar arm: enclosure tightness relative to the extremes at points.
    max_boxes : int
        Planar arm: sub-box budget.
    points : int
        Panda: grid points per given joint (>= 2).
    safety : float
        Panda: factor on the largest sampled gradient (>= 1).

    Returns
    -------
    LambdaRange

    Raises
    ------
    ParameterError
        Unknown joint, non-finite or reversed range.
    AnalysisError
        The region reaches a singular configuration, or the bound cannot be made.
    """
    s = load_arm_scenario(scenario)
    if isinstance(s, PlanarScenario):
        j = _check_joints(joints, 2)
        if "q1" not in j or "q2" not in j:
            q = s.contact_state().q
            j = {"q1": j.get("q1", (q[0], q[0])), "q2": j.get("q2", (q[1], q[1]))}
        return _planar_range(s.arm, s.wall, j, rtol, max_boxes)
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ParameterError("points", points, "an integer >= 2 (grid points per joint)")
    if not (isinstance(safety, (int, float)) and math.isfinite(safety) and safety >= 1.0):
        raise ParameterError("safety", safety, "a finite number >= 1")
    return _panda_range(s, _check_joints(joints, 7), points, float(safety))


def certify_region(scenario, joints: Mapping[str, Any], box: Mapping[str, Any] | None = None, *,
                   overrides: Mapping[str, Any] | None = None, max_boxes: int = 50_000,
                   **range_options) -> RegionCertificate:
    """Theorem 1 for every contact configuration in a box of joint angles.

    Parameters
    ----------
    scenario : PlanarScenario, PandaScenario or str
        An arm scenario (``"planar-press"``, ``"panda-press"``, a TOML path).
    joints : mapping
        Joint ranges [rad] (:func:`lambda_n_range`).
    box : mapping, optional
        Ranges of other parameters of Theorem 1 (``k_e``, ``b_f``, ...), as
        :func:`fmu_switch.stability.certify` takes them; not ``M``, which is
        the range of ``Lambda_n``.
    overrides : mapping, optional
        Arm scenario overrides applied first (``{"b_f": 9000}``).
    max_boxes : int
        Sub-box budget of the 1-DOF certificate.
    **range_options
        ``rtol``, ``max_boxes`` (as ``range_max_boxes``), ``points``, ``safety`` of
        :func:`lambda_n_range`.

    Returns
    -------
    RegionCertificate

    Raises
    ------
    ParameterError
        A bad joint range or box (``M`` in it).
    AnalysisError
        A singular region, or joint friction whose ``b`` over the region is not enclosed.
    """
    s = load_arm_scenario(scenario)
    if overrides:
        s = s.with_overrides(overrides)
    joints = _check_joints(joints, 2 if isinstance(s, PlanarScenario) else 7)
    box = dict(check_box(box)) if box else {}
    if "M" in box:
        raise ParameterError("M", box["M"], "no range: M is Lambda_n over the region")
    opts = dict(range_options)
    if "range_max_boxes" in opts:
        opts["max_boxes"] = opts.pop("range_max_boxes")
    lam = lambda_n_range(s, joints, **opts)
    q_c = s.contact_state().q if isinstance(s, PlanarScenario) else s.contact_joints()
    one = s.one_dof(q_c)
    if one.manipulator.b != 0.0 and "b" not in box:
        raise AnalysisError(f"the arm has joint friction (b = {one.manipulator.b:.4g} N s/m along the "
                            f"normal at the contact point), whose range over the region is not enclosed: "
                            f"give it as a box range, e.g. b=LO..HI")
    cert = certify(one, {**box, "M": (lam.lo, lam.hi)}, max_boxes=max_boxes)
    return RegionCertificate(s.name, joints, lam, cert)
