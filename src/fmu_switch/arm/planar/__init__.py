"""The 2-link planar arm: closed-form dynamics, the PlanarArm FMU, its operational-space law.

Modules: :mod:`~fmu_switch.arm.planar.model` (kinematics, dynamics,
``Lambda_n`` in closed form), :mod:`~fmu_switch.arm.planar.plant` (the
PlanarArm FMU and an independent scipy integration),
:mod:`~fmu_switch.arm.planar.controller` (operational-space decomposition with
(3a)/(3b) along the normal), :mod:`~fmu_switch.arm.planar.scenario` (its
scenario files' ``[arm]`` and ``[wall]`` tables), :mod:`~fmu_switch.arm.planar.cosim`
(its law on the one arm loop), :mod:`~fmu_switch.arm.planar.analysis`
(Theorem 1 with ``M = Lambda_n(q)`` over contact points),
:mod:`~fmu_switch.arm.planar.figures`.
"""

__all__: list[str] = []
