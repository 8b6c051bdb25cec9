"""The paper's law on a 2-link planar arm: the switched law along the wall normal in operational space.

Modules: :mod:`~fmu_switch.arm.model` (kinematics, dynamics, ``Lambda_n``),
:mod:`~fmu_switch.arm.controller` (operational-space decomposition with
(3a)/(3b) along the normal), :mod:`~fmu_switch.arm.plant` (the PlanarArm FMU
and an independent scipy integration), :mod:`~fmu_switch.arm.scenario`
(arm scenario files), :mod:`~fmu_switch.arm.cosim` (the fixed-rate master),
:mod:`~fmu_switch.arm.analysis` (Theorem 1 with ``M = Lambda_n(q)``).
"""

from .controller import ArmCommand, ArmController
from .cosim import ARM_COLUMNS, run_arm, simulate_arm
from .model import ArmState, PlanarArm, Wall, effective_damping, wall_force
from .plant import PlanarArmFMU, ReferenceArm, arm_fmu
from .scenario import (ArmScenario, arm_scenario_names, decoupled_wall, is_arm_scenario,
                       load_arm_scenario)

__all__ = ["ArmCommand", "ArmController", "ARM_COLUMNS", "run_arm", "simulate_arm", "ArmState",
           "PlanarArm", "Wall", "effective_damping", "wall_force", "PlanarArmFMU", "ReferenceArm",
           "arm_fmu", "ArmScenario", "arm_scenario_names", "decoupled_wall", "is_arm_scenario",
           "load_arm_scenario"]
