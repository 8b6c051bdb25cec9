"""The 7-joint Franka Panda: pinocchio dynamics, a plant FMU, a MuJoCo cross-check.

Needs PyPI ``pin`` (pinocchio 4) and ``example-robot-data`` (the test extra);
the MuJoCo cross-check also ``mujoco``. Modules:
:mod:`~fmu_switch.arm.panda.model` (kinematics, dynamics, ``Lambda_n``),
:mod:`~fmu_switch.arm.panda.plant` (the PandaPlant FMUs and an independent
scipy plant), :mod:`~fmu_switch.arm.panda.compiled` (C generated from the
model: the compiled PandaPlant FMU and the law's library), :mod:`~fmu_switch.arm.panda.controller` (operational space
with (3a)/(3b) along the normal), :mod:`~fmu_switch.arm.panda.scenario`
(``panda-press``), :mod:`~fmu_switch.arm.panda.cosim` (its law on
the one arm loop, single runs and families in lockstep), :mod:`~fmu_switch.arm.panda.analysis` (Theorem 1 with
``M = Lambda_n``), :mod:`~fmu_switch.arm.panda.mujoco_check`,
:mod:`~fmu_switch.arm.panda.figures`. Nothing is imported here, so that
``fmu_switch.arm`` loads without pinocchio.
"""

__all__: list[str] = []
