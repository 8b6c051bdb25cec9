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
from ..sample_loop import run_samples
from ..provenance import fmu_provenance, package_version
from ..status import Fault, RunStatus, diverged
from ..trajectory import trajectory_for

__all__ = ["ONE_DOF_COLUMNS", "ArmCommand", "ArmStep", "ArmLaw", "CompiledStretch", "run_arm_loop", "run_arm_batch",
           "run_arm"]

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


class CompiledStretch:
    """One run's stretch of an arm's law and exchange in C, which runs in lockstep with its family's.

    The loop calls ``stretch(k) -> (k_next, failure)`` (:class:`ArmLaw`'s
    ``native``); :meth:`run_together` runs the stretches of N runs in one
    compiled call, time-major, per sample every run still going, each
    stopping alone. The C function of an arm (``fmu_switch_planar_run_many``,
    ``fmu_switch_panda_run_many``) is called as
    ``run_many(ctxs, params, N, k, n, refs, law_out, bound, k_out, status)``:
    the runs' exchange contexts and law parameters, four reference pointers
    per run (``x_d``, ``dx_d``, ``ddx_d``, ``F_d`` of (4)/(5)), a pointer per
    run to its law's outputs (``n_law`` values per sample); ``status[i]`` is 0
    at the last row, -1 at a row past the bound, or the FMI status of a
    failed call, ``k_out[i]`` the row it stopped at. A single run is a call
    of one, so each run's rows are its single run's bit for bit (the runs
    share nothing but the call).

    A subclass gives ``_fill(a, b)``: the loop's rows ``a .. b - 1`` from
    ``Y`` (the plant's outputs), ``U`` (the torques) and ``L`` (the law's outputs).

    Parameters
    ----------
    run_many : ctypes function
        The arm's C loop.
    params : ctypes.Structure
        Its law's parameters for this run.
    plant : object
        The started plant: ``native_context(U, Y, h)``, ``advanced_to(k, h)``,
        ``call_failed(which, status)``.
    n, t, refs, rows, bound
        The loop's: the last row, the time column, the normal's references,
        the rows to fill, the plant's divergence bound [m].
    h : float
        Sample period [s] (``1 / rate``, as the loop's sample times).
    n_out, n_in, n_law : int
        The plant's outputs, its torque inputs, the law's outputs per sample.
    """

    def __init__(self, run_many, params, plant, n: int, t, refs, rows, bound: float, h: float,
                 n_out: int, n_in: int, n_law: int):
        from ..fastpath import address
        self._run_many, self.params = run_many, params
        self._plant, self._n, self._t, self._rows, self._h = plant, n, t, rows, h
        self._bound = float(bound)
        self.Y = np.zeros((n + 1, n_out))
        self.U = np.zeros((n + 1, n_in))
        self.L = np.zeros((n + 1, n_law))
        self._ref = [np.ascontiguousarray(r, dtype=float) for r in refs]
        self.ref_ptrs = [address(r) for r in self._ref]
        self.ctx = plant.native_context(self.U, self.Y, h)
        self._ready: dict = {}              # k -> (k_next, failure) computed by run_together

    def __call__(self, k: int):
        ready = self._ready.pop(k, None)
        return ready if ready is not None else self.run_together([self], k)[0]

    @staticmethod
    def run_together(stretches, k: int) -> list:
        """Run every stretch from row ``k`` in compiled lockstep calls; each one's ``(k_next, failure)``.

        One call per C function, grid and bound (a family's runs share all
        three, unless their models compile to other libraries).

        Parameters
        ----------
        stretches : sequence of CompiledStretch
            Of runs on the same grid (the loop's family).
        k : int
            The row each starts from.

        Returns
        -------
        list of (int, FmuError or None)
            In the order of ``stretches``.
        """
        groups: dict = {}
        for i, st in enumerate(stretches):
            groups.setdefault((id(st._run_many), st._n, st._bound, type(st.params)), []).append(i)
        done: list = [None] * len(stretches)
        for members in groups.values():
            for i, result in zip(members, CompiledStretch._call([stretches[i] for i in members], k)):
                done[i] = result
        return done

    @staticmethod
    def _call(stretches, k: int) -> list:
        """One lockstep call for stretches of one C function, grid and bound."""
        import ctypes

        from ..fastpath import AdvanceContext
        N, first = len(stretches), stretches[0]
        ctxs = (AdvanceContext * N)(*[s.ctx for s in stretches])
        params = (type(first.params) * N)(*[s.params for s in stretches])
        refs = (ctypes.c_void_p * (4 * N))(*[a for s in stretches for a in s.ref_ptrs])
        law_out = (ctypes.c_void_p * N)(*[s.L.ctypes.data for s in stretches])
        k_out, status = (ctypes.c_int * N)(), (ctypes.c_int * N)()
        first._run_many(ctxs, params, N, k, first._n, refs, law_out, ctypes.c_double(first._bound), k_out, status)
        done = []
        for i, s in enumerate(stretches):
            s.ctx = ctxs[i]                        # its `failed` field, as the C call left it
            done.append(s._collect(k, k_out[i], status[i]))
        return done

    def _collect(self, k: int, k_out: int, status: int):
        """Rows ``k ..`` that the C call completed into the loop's rows; ``(k_next, failure)``."""
        done = k_out + 1 if status > 1 else k_out      # rows k .. done - 1 are complete
        # steps taken from t0: one per row reached, and the step before a failed get of the next row
        self._plant.advanced_to(k_out + (1 if status > 1 and self.ctx.failed == 0 else 0), self._h)
        if done > k:
            rows = self._rows
            rows[k:done, 0] = self._t[k:done]
            for j, r in enumerate(self._ref):
                rows[k:done, 5 + j] = r[k:done]
            self._fill(k, done)
        if status > 1:
            return k_out, self._plant.call_failed(self.ctx.failed, status)
        return k_out, None

    def _fill(self, a: int, b: int) -> None:      # pragma: no cover - every arm gives its own
        raise NotImplementedError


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
    stops alone. Every plant is closed at the end. A plant that does not start
    (a refused parameter) raises for the whole batch, before any sample: a
    sweep then runs the family one by one to record the run that breaks it.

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
    # before anything is allocated: every run's rows, time and references, the frames' copies and,
    # for a compiled stretch, its buffers (the plant's outputs, the torques, the law's values)
    width = max(len(ONE_DOF_COLUMNS) + len(law.columns) + 5
                + (len(getattr(p, "_out", ())) + len(getattr(p, "_in", ())) + 5 if law.native is not None else 0)
                for p, law in zip(plants, laws))
    check_memory(record_bytes(step_count(s0.t0, s0.t_end, s0.rate), width, runs=N), s0)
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
        """The run on the package's sample loop (:func:`fmu_switch.sample_loop.run_samples`)."""
        plant, law, rows, bound = self.plant, self.law, self.rows, self.bound
        t, n, h = self.t, self.n, self.h
        x_d, dx_d, ddx_d, F_d = self.refs
        held = None                                 # the torques of the row commanded last

        def command(k):
            """Measure row k, check it by the plant's bound, the arm's law: None, or how the run stops."""
            nonlocal held
            y = plant.outputs()
            x_n, v_n = y["x_n"], y["v_n"]
            if not (math.isfinite(x_n) and math.isfinite(v_n)) or abs(x_n) > bound:   # the plant's own bound
                name, value = ("v_n", v_n) if math.isfinite(x_n) and abs(x_n) <= bound else ("x_n", x_n)
                return (RunStatus.DIVERGED, *diverged(name, value, float(t[k]), " m" if name == "x_n" else " m/s"))
            c = law.command(t[k], y, x_d[k], dx_d[k], ddx_d[k], F_d[k])
            rows[k, :10] = (t[k], x_n, v_n, y["F_e"], c.F_n, x_d[k], dx_d[k], ddx_d[k], F_d[k],
                            1.0 if c.contact else 0.0)
            rows[k, 10:] = c.extra
            self.last, held = k, c.tau
            return None

        def step(k):
            plant.step(held, h)

        def stretch(k):
            """Rows k .. in C; the loop checks the row it stops at (a failure stops the run there)."""
            k_next, failure = self.stretch(k)
            self.last = max(self.last, k_next - 1)
            return k_next, failure

        k, stop = run_samples(n, command, step, stretch=None if self.stretch is None else stretch)
        if isinstance(stop, Exception):          # an FMU call of the stretch failed: rows up to k are complete
            self.last = k
            raise stop
        if stop is not None:
            self.status, self.error, self.fault = stop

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
