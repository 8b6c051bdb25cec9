"""The fixed-rate sample loop of every arm: one loop, a law adapter and a plant per arm.

The sampling of :mod:`fmu_switch.cosim`: row ``k`` at ``t_k = t0 + k h``
(:func:`fmu_switch.pipeline.sample_times`: an integer counter, never
accumulated), measurements at ``t_k``, torques held over ``[t_k, t_k + h)``,
the normal's references the 1-DOF trajectory of the scenario's profile
((4)/(5), :func:`fmu_switch.trajectory.trajectory_for`). The last row holds
the measurement at t_end (its command is computed but not applied).

What differs between arms is behind two small interfaces, so that the loop,
its divergence rule, its fault report and its result are written once:

* the **plant** (:class:`~fmu_switch.arm.planar.plant.PlanarArmFMU`, the Panda's
  FMU, the scipy references, MuJoCo): ``start(t0)``, ``outputs()`` (a dict
  with ``x_n``, ``v_n``, ``F_e`` and the arm's own), ``step(tau, h)``,
  ``close()``, ``describe()`` (model name, FMI version, GUID, path) and
  ``DIVERGED``, the distance along the normal [m] beyond which a run has
  diverged (declared by the plant: a 2-link arm of 1 m links is not a 7-joint
  arm reaching 0.85 m);
* the **law** (:class:`ArmLaw`): per sample, from the plant's outputs and the
  references, the normal force ``F_n`` of (3a)/(3b), the contact mode, the
  joint torques and the arm's own columns.

The result has the 1-DOF columns with the normal in the place of the 1-DOF
coordinate (``x = x_n``, ``v = v_n``, ``F_c = F_n``), so
:func:`fmu_switch.metrics.bounce_label` and :func:`~fmu_switch.metrics.run_metrics`
read it unchanged, then the arm's columns; its ``attrs`` carry every key of
a 1-DOF result (status, fault, stopped_at, guid, controller, measurement,
switch_on, provenance, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import pandas as pd

from ..errors import FmuError
from ..interface import MODES, SIGNAL_UNITS
from ..pipeline import sample_times, step_count
from ..recording import check_memory, record_bytes
from ..provenance import fmu_provenance, package_version
from ..status import Fault, RunStatus, diverged
from ..trajectory import trajectory_for

__all__ = ["ONE_DOF_COLUMNS", "ArmCommand", "ArmStep", "ArmLaw", "run_arm_loop", "run_arm_batch", "run_arm"]

#: the 1-DOF result's columns, first in every arm result (the normal in the 1-DOF coordinate's place)
ONE_DOF_COLUMNS = ("time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode")


@dataclass(frozen=True)
class ArmCommand:
    """One sample's output of an arm's operational-space law (the planar arm's and the 7-joint arm's).

    Attributes
    ----------
    tau : numpy.ndarray
        Joint torques [N m], one per joint.
    F_n : float
        Operational-space force along the normal, (3a) or (3b) [N].
    F_t : float or None
        Along the tangent [N] (the planar arm's tangential tracking); None
        for a law without one (the 7-joint arm holds its pose instead).
    M_a : float
        The normal inertia estimate used in (3a) [kg].
    contact : bool
        Force control (3b) active.
    """

    tau: np.ndarray
    F_n: float
    F_t: float | None
    M_a: float
    contact: bool


@dataclass(frozen=True)
class ArmStep:
    """What an arm's law gives for one sample.

    Attributes
    ----------
    F_n : float
        The normal force of (3a)/(3b) [N] (the ``F_c`` column).
    contact : bool
        The law's mode: (3b) contact, else (3a) free motion.
    tau : sequence of float
        Joint torques held over the next period [N m].
    extra : sequence of float
        The arm's own columns of this row (``ArmLaw.columns``), in order.
    """

    F_n: float
    contact: bool
    tau: Sequence[float]
    extra: Sequence[float]


@dataclass(frozen=True)
class ArmLaw:
    """An arm's operational-space law as the loop calls it.

    Attributes
    ----------
    columns : tuple of str
        The arm's own result columns, after :data:`ONE_DOF_COLUMNS`.
    units : dict
        Their units.
    command : callable
        ``command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep``: ``y`` the plant's
        outputs at ``t_k``, the rest the normal's references (4)/(5) there.
    name : str
        The law as a result's ``attrs["controller"]`` names it.
    native : callable, optional
        ``native(plant, n, t, refs, rows, bound)`` -> a *stretch* or None: the law and
        the exchange compiled (``_native/``), for this plant and run, bit for bit
        ``command``. ``stretch(k)`` runs rows ``k ..`` in C, writes the rows it
        completes into ``rows`` and returns ``(k_next, failure)``: the loop goes on
        in Python at row ``k_next`` (a row to check in full, or the last row),
        or, with a ``failure`` (an FmuError, rows up to ``k_next`` complete),
        ends the run as the plant's own error would. None: no compiled form.
    """

    columns: tuple
    units: dict
    command: Callable[..., ArmStep]
    name: str
    native: Callable | None = None


def run_arm_loop(scenario, plant, law: ArmLaw) -> pd.DataFrame:
    """Run an arm scenario: the plant started at ``scenario.t0``, stepped at the rate, closed at the end.

    A lockstep batch of one (:func:`run_arm_batch`).

    Parameters
    ----------
    scenario : PlanarScenario or PandaScenario
        Its ``one_dof()`` model gives the profile's references; ``rate``,
        ``t0``, ``t_end``, ``name``, ``parameters()``.
    plant : object
        The arm's plant (module docstring).
    law : ArmLaw

    Returns
    -------
    pandas.DataFrame
        :data:`ONE_DOF_COLUMNS` then ``law.columns`` (``mode`` categorical);
        ``attrs`` as a 1-DOF result's: ``status`` (a
        :class:`~fmu_switch.status.RunStatus`: ``"ok"``, ``"diverged"`` past the
        plant's ``DIVERGED`` or at a non-finite x_n, v_n, ``"fmu-error"`` for an
        FMU's error, ``"error"`` for another plant's failure), ``error``,
        ``fault`` (:class:`~fmu_switch.status.Fault` as a dict), ``stopped_at``
        (time of the last row of a run that ended early), the plant's
        ``model_name``, ``fmi_version``, ``guid``, ``fmu``, and ``controller``,
        ``measurement`` (ideal), ``switch_on`` (``"x"``), ``provenance``.
    """
    return run_arm_batch([scenario], [plant], [law])[0]


def run_arm_batch(scenarios: Sequence, plants: Sequence, laws: Sequence[ArmLaw]) -> list[pd.DataFrame]:
    """N arm runs of one family (the same rate, t0 and t_end) in lockstep; each result its single run's bit for bit.

    Every plant is started, then the runs whose laws have compiled stretches
    of one kind (``ArmLaw.native`` with a ``run_together``, the planar arm's)
    advance together sample by sample in one C call, time-major; whatever is
    left of each run (its last row, a row to check in full, a run without a
    compiled law) goes on in Python, run by run. A run that fails or diverges
    stops alone. Every plant is closed at the end.

    Parameters
    ----------
    scenarios : sequence of ArmScenario
    plants : sequence
        One plant per run (instances of one FMU: one library), not started.
    laws : sequence of ArmLaw
        One law per run.

    Returns
    -------
    list of pandas.DataFrame
        As :func:`run_arm_loop` returns each.

    Raises
    ------
    ParameterError
        Sequences of different lengths, or runs on different grids.
    """
    from ..errors import ParameterError
    N = len(scenarios)
    if len(plants) != N or len(laws) != N:
        raise ParameterError("plants", len(plants), f"one plant and one law per run: {N}")
    grids = {(s.rate, s.t0, s.t_end) for s in scenarios}
    if len(grids) > 1:
        raise ParameterError("scenarios", sorted(grids)[:3], "runs of one family: the same rate, t0 and t_end")
    if N == 0:
        return []
    s0 = scenarios[0]
    # before anything is allocated: every run's rows, time and references, and the frames' copies
    check_memory(record_bytes(step_count(s0.t0, s0.t_end, s0.rate),
                              max(len(ONE_DOF_COLUMNS) + len(law.columns) for law in laws) + 5, runs=N), s0)
    runs, results = [], []
    try:
        for s, p, law in zip(scenarios, plants, laws):
            runs.append(_ArmRun(s, p, law))
        together: dict = {}
        for r in runs:
            group = getattr(r.stretch, "run_together", None)
            if group is not None and r.n > 0:
                together.setdefault(group, []).append(r.stretch)
        for group, stretches in together.items():
            if len(stretches) > 1:       # a run alone computes its stretch when its loop asks
                for st, ready in zip(stretches, group(stretches, 0)):
                    st._ready[0] = ready
        for r in runs:
            results.append(r.finish())         # closes its plant
        return results
    finally:
        for p in plants[len(results):]:        # the runs that did not finish (a plant that did not start)
            p.close()


class _ArmRun:
    """One arm run of the loop: prepared (rows, references, plant started), then looped and made a frame."""

    def __init__(self, scenario, plant, law: ArmLaw):
        self.scenario, self.plant, self.law = scenario, plant, law
        self.columns = ONE_DOF_COLUMNS + tuple(law.columns)
        self.traj = trajectory_for(scenario.one_dof())
        self.h, self.n, self.t = sample_times(scenario)
        self.refs = self.traj(self.t)
        self.rows = np.full((self.n + 1, len(self.columns)), np.nan)
        self.bound = float(plant.DIVERGED)
        self.status, self.error, self.fault, self.last = RunStatus.OK, None, None, -1
        self.stretch = None
        plant.start(scenario.t0)
        try:
            if law.native is not None:
                self.stretch = law.native(plant, self.n, self.t, self.refs, self.rows, self.bound)
        except Exception as exc:
            self._failed(exc)

    def _failed(self, exc: Exception) -> None:
        """An FMU error or a failed reference integration ends the run."""
        self.status = RunStatus.FMU_ERROR if isinstance(exc, FmuError) else RunStatus.ERROR
        self.error = f"{type(exc).__name__}: {exc}"
        last = self.last
        self.fault = _fault_of(exc, self.status, float(self.t[last]) if last >= 0 else float(self.scenario.t0),
                               self.plant)

    def finish(self) -> pd.DataFrame:
        """The loop from row 0 (after any stretch computed in lockstep), the plant closed, the frame."""
        if self.status == RunStatus.OK:
            try:
                self._loop()
            except Exception as exc:       # an FMU error or a failed reference integration ends the run
                self._failed(exc)
        self.plant.close()
        return self._frame()

    def _loop(self) -> None:
        plant, law, stretch, rows, bound = self.plant, self.law, self.stretch, self.rows, self.bound
        t, n, h = self.t, self.n, self.h
        x_d, dx_d, ddx_d, F_d = self.refs
        k = 0
        while k <= n:
            if stretch is not None and k < n:       # rows k .. in C; the loop checks the row it stops at
                k, failure = stretch(k)
                self.last = max(self.last, k - 1)
                if failure is not None:
                    self.last = k
                    raise failure
            y = plant.outputs()
            x_n, v_n = y["x_n"], y["v_n"]
            if not (math.isfinite(x_n) and math.isfinite(v_n)) or abs(x_n) > bound:   # the plant's own bound
                name, value = ("v_n", v_n) if math.isfinite(x_n) and abs(x_n) <= bound else ("x_n", x_n)
                self.status = RunStatus.DIVERGED
                self.error, self.fault = diverged(name, value, float(t[k]), " m" if name == "x_n" else " m/s")
                return
            c = law.command(t[k], y, x_d[k], dx_d[k], ddx_d[k], F_d[k])
            rows[k, :10] = (t[k], x_n, v_n, y["F_e"], c.F_n, x_d[k], dx_d[k], ddx_d[k], F_d[k],
                            1.0 if c.contact else 0.0)
            rows[k, 10:] = c.extra
            self.last = k
            if k < n:
                plant.step(c.tau, h)
            k += 1

    def _frame(self) -> pd.DataFrame:
        scenario, law, columns, status, last, t = self.scenario, self.law, self.columns, self.status, self.last, self.t
        df = pd.DataFrame(self.rows[: last + 1], columns=list(columns))
        df["mode"] = pd.Categorical.from_codes((df["mode"].to_numpy() > 0.5).astype(np.int8), categories=list(MODES))
        info = dict(self.plant.describe())
        interface = info.pop("interface", "cs")
        units = {**{c: SIGNAL_UNITS.get(c, "") for c in ONE_DOF_COLUMNS}, "mode": "", **law.units}
        provenance = {"controller": {"law": law.name}, "package": package_version()}
        if info.get("fmu"):
            provenance["fmu"] = fmu_provenance(info["fmu"], info.get("guid"))
        df.attrs.update(scenario=scenario.name, parameters=scenario.parameters(),
                        units={c: units[c] for c in columns},
                        contact_windows=[list(w) for w in self.traj.contact_windows],
                        status=status, error=self.error, fault=None if self.fault is None else self.fault.to_dict(),
                        stopped_at=None if status == RunStatus.OK else (float(t[last]) if last >= 0 else None),
                        rate=scenario.rate, h=self.h, interface=interface, controller=law.name,
                        measurement={"encoder_resolution": 0.0, "force_noise": 0.0, "delay": 0, "seed": 0},
                        switch_on="x", skipped_parameters=[], provenance=provenance, **info)
        return df


def run_arm(scenario, plant, controller=None) -> pd.DataFrame:
    """Run an arm scenario on a plant under its arm's law (the arm's ``cosim.law``) with :func:`run_arm_loop`.

    Parameters
    ----------
    scenario : ArmScenario
        A planar arm's or a Panda's scenario.
    plant : object
        A plant of that arm (its FMU, the scipy reference, MuJoCo's), started
        here at ``scenario.t0`` and closed at the end.
    controller : optional
        The arm's controller (default: the scenario's own).

    Returns
    -------
    pandas.DataFrame
        The arm's columns, ``attrs`` as a 1-DOF result's.
    """
    from .kinds import arm_kind
    return run_arm_loop(scenario, plant, arm_kind(scenario).law(scenario, controller))


def _fault_of(exc: BaseException, status: RunStatus, t_k: float, plant) -> Fault:
    """The fault of a plant's failure: the FMI function and its status where an FMI call failed (as a 1-DOF run's)."""
    from ..errors import FMI_STATUS
    call = next((e for e in (exc, exc.__context__, exc.__cause__)
                 if e is not None and hasattr(e, "function") and isinstance(getattr(e, "status", None), int)), None)
    if call is None:
        return Fault(status, time=t_k)
    code = int(call.status)
    name = FMI_STATUS[code] if 0 <= code < len(FMI_STATUS) else f"illegal status {code}"
    return Fault(status, time=t_k, function=str(call.function), status=code, status_name=name,
                 log=list(getattr(plant, "log", []))[-20:])
