"""The paper's law on arms: the switched law along a contact plane's normal, in operational space.

Shared by every arm: :mod:`~fmu_switch.arm.loop` (the one fixed-rate loop of
every arm), :mod:`~fmu_switch.arm.kinds` (which arm a scenario is for),
:mod:`~fmu_switch.arm.region` (Theorem 1 over a region of joint space). One
package per arm, each with the same modules (``model``, ``plant``,
``controller``, ``scenario``, ``cosim``, ``analysis``, ``figures``):
:mod:`~fmu_switch.arm.planar` (2 links, closed forms, the PlanarArm FMU) and
:mod:`~fmu_switch.arm.panda` (the 7-joint Franka Panda by pinocchio, a
pythonfmu plant, a MuJoCo cross-check).
"""

from .._lazy import lazy_exports

# Loaded on first use: the entry points ask which arm a scenario is for (arm.kinds) without
# importing the arms' models, plants and masters (pandas, fmpy, scipy; pinocchio for the Panda).
_LAZY = {
    "loop": ("ArmCommand", "run_arm", "run_arm_loop"),
    "planar.controller": ("PlanarController",),
    "planar.cosim": ("PLANAR_COLUMNS", "simulate_planar"),
    "model": ("ArmModel", "ContactPlane"),
    "analysis": ("certify_arm", "theorem1_along_path", "confusion_table"),
    "planar.model": ("ArmState", "PlanarArm", "effective_damping"),
    "planar.plant": ("PlanarArmFMU", "ReferenceArm", "planar_arm_fmu"),
    "scenario": ("ArmScenario", "arm_scenario_names", "is_arm_scenario", "load_arm_scenario"),
    "planar.scenario": ("PlanarScenario", "decoupled_wall"),
}

__all__ = [name for names in _LAZY.values() for name in names]

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
