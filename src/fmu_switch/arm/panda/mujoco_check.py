"""An independent cross-check of panda-press in MuJoCo: the same URDF, gains, law and surface.

:func:`mujoco_panda` compiles example-robot-data's Panda URDF with MuJoCo's own
URDF importer (meshes dropped, fingers fixed -- MuJoCo then fuses the hand and
fingers into link 7, as pinocchio's reduced model does), adds a site and a
frictionless sphere of radius ``r`` at the tool point and a table plane
``r`` below the scenario's contact point, so that MuJoCo's contact distance
is ``-x_n``. :class:`MujocoPanda` is a plant with the interface of
:mod:`~fmu_switch.arm.panda.plant` (``start/outputs/step/close``), so
the same master and controller (:func:`~fmu_switch.arm.loop.run_arm`)
drive it; it takes ``substeps`` MuJoCo steps per control period with the
torque held.

The surface is MuJoCo's soft constraint, not the Kelvin-Voigt law (2). The
direct ``solref = (-k_e / Lambda_n, -b_e / Lambda_n)`` (``Lambda_n`` at the
contact pose) gives its reference acceleration the wall's stiffness and
damping per unit of the inertia the contact meets; with an impedance ``d``
the contact-space dynamics are then (MuJoCo's modelling guide, "Solver
parameters")

    a = (1 - d) a_0 - (k_e x_n + b_e v_n) / Lambda_n,   F_e = k_e x_n + b_e v_n + d Lambda_n a_0

with ``a_0`` the tool's acceleration without the contact: compared with (2),
the contact also absorbs the fraction ``d`` of every applied force (the
controller's push included) and its force is clipped at zero. MuJoCo's
default impedance (``solimp = 0.9 0.95 0.001 0.5 2``) is the cross-check
(``impedance="default"``); ``impedance="minimal"`` (``d = 1e-4``, MuJoCo's
floor) shows how much of the difference is the impedance: there MuJoCo's
contact approaches (2) without adhesion. Neither is tuned to match.
"""

from __future__ import annotations

import re

import numpy as np

from ...errors import FmuSwitchError, ParameterError
from .model import panda_urdf
from ..scenario import load_arm_scenario
from .scenario import PandaScenario

__all__ = ["mujoco_panda", "MujocoPanda", "simulate_mujoco", "comparison_table", "IMPEDANCES"]

#: solimp for each impedance choice
IMPEDANCES = {"default": (0.9, 0.95, 0.001, 0.5, 2.0), "minimal": (1e-4, 1e-4, 0.001, 0.5, 1.0)}


def _mujoco():
    try:
        import mujoco
    except ImportError:
        from .model import RobotPackageError
        raise RobotPackageError("the MuJoCo cross-check needs mujoco: pip install mujoco "
                                "(or the project's test extra)") from None
    return mujoco


def mujoco_panda(scenario: PandaScenario, *, impedance: str = "default", timestep: float = 1e-5,
                 radius: float = 0.005):
    """The scenario's Panda, tool sphere and table compiled by MuJoCo.

    Parameters
    ----------
    scenario : PandaScenario
        Its surface (normal ``-z`` only), ``k_e, b_e``, ``g``, ``b``.
    impedance : {"default", "minimal"}
        :data:`IMPEDANCES`.
    timestep : float
        MuJoCo's step [s] (Euler).
    radius : float
        Tool sphere [m]; the table sits ``radius`` below the contact point.

    Returns
    -------
    mujoco.MjModel
        With site ``tool``, geoms ``tool`` and ``table``; no joint damping
        unless the scenario's ``b``; gravity ``g``; joint limits as the URDF's.

    Raises
    ------
    ParameterError
        For an unknown impedance, a non-positive time step or radius, or a
        surface normal MuJoCo's plane cannot take here (only ``-z``: a table top).
    """
    mujoco = _mujoco()
    if impedance not in IMPEDANCES:
        raise ParameterError("impedance", impedance, "one of " + ", ".join(IMPEDANCES))
    if not (timestep > 0.0):
        raise ParameterError("timestep", timestep, "> 0 [s]")
    if not (radius > 0.0):
        raise ParameterError("radius", radius, "> 0 [m]")
    if np.max(np.abs(np.asarray(scenario.normal) - (0.0, 0.0, -1.0))) > 1e-12:
        raise ParameterError("normal", scenario.normal, "(0, 0, -1) for the MuJoCo table")
    urdf = re.sub(r"<visual>.*?</visual>", "", panda_urdf(), flags=re.S)
    urdf = re.sub(r"<collision>.*?</collision>", "", urdf, flags=re.S)
    urdf = re.sub(r'(<joint name="panda_finger_joint\d" type=)"prismatic"', r'\1"fixed"', urdf)
    # MjSpec keeps the URDF's numbers in full precision (a round trip through saved MJCF
    # would round the inertias to 6 digits: 2e-6 kg m^2 in M)
    spec = mujoco.MjSpec.from_string(urdf)
    lam = scenario.lambda_n()
    spec.option.timestep = float(timestep)
    spec.option.gravity = [0.0, 0.0, -scenario.g]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    solref = [-scenario.k_e / lam, -scenario.b_e / lam]
    solimp = list(IMPEDANCES[impedance])
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE,
                            pos=[0.0, 0.0, scenario.point[2] - radius], size=[2.0, 2.0, 0.01],
                            condim=1, solref=solref, solimp=solimp)
    tcp = spec.body("panda_hand_tcp")
    tcp.add_site(name="tool", pos=[0.0, 0.0, 0.0])
    tcp.add_geom(name="tool", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0.0, 0.0], mass=0.0,
                 condim=1, solref=solref, solimp=solimp)
    for j in spec.joints:
        j.damping = [float(scenario.b), 0.0, 0.0]      # MuJoCo 4: a 3-vector (linear first)
    model = spec.compile()
    return model


class MujocoPanda:
    """The MuJoCo Panda as a plant of :func:`~fmu_switch.arm.loop.run_arm`.

    Parameters
    ----------
    scenario : PandaScenario
    q0, dq0 : array_like
    impedance : {"default", "minimal"}
    timestep : float
        MuJoCo's step [s]; ``substeps = round(1 / (rate timestep))`` per control period.
    """

    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged (the arm reaches about 0.85 m)
    DIVERGED = 1.0

    def __init__(self, scenario: PandaScenario, q0, dq0=None, *, impedance: str = "default",
                 timestep: float = 1e-5):
        self._mj = _mujoco()
        self.scenario = scenario
        self.model = mujoco_panda(scenario, impedance=impedance, timestep=timestep)
        self.data = self._mj.MjData(self.model)
        self.q0 = np.asarray(q0, dtype=float)
        self.dq0 = np.zeros(7) if dq0 is None else np.asarray(dq0, dtype=float)
        n = 1.0 / (scenario.rate * timestep)
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ParameterError("timestep", timestep, f"1 / (rate k) for an integer k >= 1 (rate {scenario.rate})")
        self.substeps = int(round(n))
        self._site = self.model.site("tool").id
        self._tool = self.model.geom("tool").id
        self._table = self.model.geom("table").id
        self._d_w = scenario.plane().d_w
        self.time = 0.0

    def describe(self) -> dict:
        """Model name (MuJoCo, no FMU), for a result's attrs."""
        return {"model_name": "MujocoPanda", "fmi_version": None, "guid": None, "fmu": None}

    def start(self, t0: float = 0.0) -> None:
        """Set the state and clock."""
        mj = self._mj
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.q0
        self.data.qvel[:] = self.dq0
        self.data.time = t0
        mj.mj_forward(self.model, self.data)
        self.time = t0

    def contact_force(self) -> float:
        """Normal force of the tool-table contacts [N] (>= 0)."""
        mj = self._mj
        f = np.zeros(6)
        total = 0.0
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if {int(c.geom1), int(c.geom2)} == {self._tool, self._table}:
                mj.mj_contactForce(self.model, self.data, i, f)
                total += float(f[0])
        return total

    def outputs(self) -> dict[str, float]:
        """The plant's outputs (:data:`~fmu_switch.arm.panda.plant.OUTPUTS`); ``Lambda_n`` from MuJoCo's M.

        ``F_e`` is the contact force at the current state with the torque
        last held (MuJoCo's force depends on the applied forces).
        """
        mj, m, d = self._mj, self.model, self.data
        mj.mj_forward(m, d)          # mj_step leaves positions and contacts of the step's start
        p = np.array(d.site_xpos[self._site])
        jacp = np.zeros((3, m.nv))
        mj.mj_jacSite(m, d, jacp, None, self._site)
        Jn = -jacp[2]                                         # n = -z
        x = np.zeros(m.nv)
        mj.mj_solveM(m, d, x.reshape(1, -1), Jn.reshape(1, -1))
        out = {f"q{i + 1}": float(d.qpos[i]) for i in range(7)}
        out.update({f"dq{i + 1}": float(d.qvel[i]) for i in range(7)})
        F = self.contact_force()
        out.update(x_n=float(-p[2] - self._d_w), v_n=float(Jn @ d.qvel), F_e=F,
                   Lambda_n=1.0 / float(Jn @ x), p_x=float(p[0]), p_y=float(p[1]), p_z=float(p[2]),
                   contact=1.0 if F > 0.0 else 0.0, t_event=float("nan"), events=float("nan"))
        return out

    def step(self, tau, h: float) -> None:
        """Hold ``tau`` over ``substeps`` MuJoCo steps (``h`` must be the scenario's period)."""
        if abs(h * self.scenario.rate - 1.0) > 1e-9:
            raise ParameterError("h", h, f"the scenario's period {1.0 / self.scenario.rate!r} s")
        self.data.qfrc_applied[:] = np.asarray(tau, dtype=float)
        for _ in range(self.substeps):
            self._mj.mj_step(self.model, self.data)
        if not np.all(np.isfinite(self.data.qpos)):
            raise FmuSwitchError(f"MuJoCo's state is not finite at t = {self.data.time}")
        self.time += h

    def close(self) -> None:
        """Nothing to release."""


def simulate_mujoco(scenario: str | PandaScenario = "panda-press", *, overrides=None,
                    impedance: str = "default", timestep: float = 1e-5):
    """Run a 7-DOF scenario on :class:`MujocoPanda` with the package's master and controller.

    Parameters
    ----------
    scenario : str or PandaScenario
    overrides : mapping, optional
        Flat parameter overrides.
    impedance : {"default", "minimal"}
    timestep : float
        MuJoCo's step [s]; the control period must be a whole number of them.

    Returns
    -------
    pandas.DataFrame
        As :func:`~fmu_switch.arm.loop.run_arm` (``F_e`` MuJoCo's contact force).
    """
    from ..loop import run_arm
    s = load_arm_scenario(scenario, overrides=overrides)
    q0, dq0 = s.initial_joints()
    return run_arm(s, MujocoPanda(s, q0, dq0, impedance=impedance, timestep=timestep))


def comparison_table(scenario: str | PandaScenario = "panda-press", b_f=(20.0, 36000.0),
                     impedances=("default", "minimal"), t_end: float | None = None, runs: dict | None = None):
    """Ours (the PandaPlant FMU) against MuJoCo, per ``b_f``: peak force, losses, settle, bouncing.

    Parameters
    ----------
    scenario : str or PandaScenario
    b_f : sequence of float
        One comparison per value [N s/m].
    impedances : sequence of str
        MuJoCo's variants (:data:`IMPEDANCES`).
    t_end : float, optional
        Shorter runs.
    runs : dict, optional
        Filled with ``(plant, b_f) -> result`` (``plant`` is ``"ours"`` or the impedance).

    Returns
    -------
    pandas.DataFrame
        One row per ``(b_f, plant)`` with :func:`~fmu_switch.arm.analysis.press_metrics`
        and ``guas`` (Theorem 1 with ``M = Lambda_n``).
    """
    import pandas as pd

    from ..analysis import certify_arm, press_metrics
    from .cosim import simulate_panda
    rows = []
    for bf in b_f:
        ov = {"b_f": bf, **({"t_end": t_end} if t_end is not None else {})}
        s = load_arm_scenario(scenario, overrides=ov)
        guas = certify_arm(s).guas
        for plant in ("ours",) + tuple(impedances):
            run = simulate_panda(s) if plant == "ours" else simulate_mujoco(s, impedance=plant)
            if runs is not None:
                runs[(plant, bf)] = run
            rows.append(dict(b_f=bf, plant="ours (FMU, (2))" if plant == "ours" else f"MuJoCo, {plant} impedance",
                             guas=guas, **press_metrics(run)))
    return pd.DataFrame(rows)
