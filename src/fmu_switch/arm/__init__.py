"""The paper's law on a 2-link planar arm: the switched law along the wall normal in operational space.

Modules: :mod:`~fmu_switch.arm.model` (kinematics, dynamics, ``Lambda_n``),
:mod:`~fmu_switch.arm.controller` (operational-space decomposition with
(3a)/(3b) along the normal), :mod:`~fmu_switch.arm.plant` (the PlanarArm FMU
and an independent scipy integration), :mod:`~fmu_switch.arm.scenario`
(arm scenario files), :mod:`~fmu_switch.arm.cosim` (its law on the one arm loop, :mod:`~fmu_switch.arm.loop`),
:mod:`~fmu_switch.arm.analysis` (Theorem 1 with ``M = Lambda_n(q)``).
"""

from .._lazy import lazy_exports

# Loaded on first use: the entry points ask which arm a scenario is for (arm.kinds) without
# importing the arms' models, plants and masters (pandas, fmpy, scipy).
_LAZY = {
    "controller": ("ArmController",),
    "loop": ("ArmCommand",),
    "cosim": ("ARM_COLUMNS", "run_arm", "simulate_arm"),
    "model": ("ArmState", "PlanarArm", "Wall", "effective_damping", "wall_force"),
    "plant": ("PlanarArmFMU", "ReferenceArm", "arm_fmu"),
    "scenario": ("ArmScenario", "arm_scenario_names", "decoupled_wall", "is_arm_scenario", "load_arm_scenario"),
}

__all__ = ["ArmCommand", "ArmController", "ARM_COLUMNS", "run_arm", "simulate_arm", "ArmState",
           "PlanarArm", "Wall", "effective_damping", "wall_force", "PlanarArmFMU", "ReferenceArm",
           "arm_fmu", "ArmScenario", "arm_scenario_names", "decoupled_wall", "is_arm_scenario",
           "load_arm_scenario"]

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
