"""The paper's law on a 7-joint arm (Franka Panda): pinocchio dynamics, a plant FMU, a MuJoCo cross-check.

Needs PyPI ``pin`` (pinocchio 4) and ``example-robot-data`` (the test extra);
the MuJoCo cross-check also ``mujoco``. Modules:
:mod:`~fmu_switch.arm.seven_dof.model` (kinematics, dynamics, ``Lambda_n``).
"""
