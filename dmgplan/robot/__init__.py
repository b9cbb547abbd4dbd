"""From gripper paths to a robot: URDF kinematics, IK, joint trajectories, reachability-aware targets.

Modules, in pipeline order: :mod:`~dmgplan.robot.model` (a URDF with two end-effectors, via
pinocchio), :mod:`~dmgplan.robot.yumi` (the bundled ABB YuMi), :mod:`~dmgplan.robot.path` (a plan's
poses re-sampled), :mod:`~dmgplan.robot.ik` (damped least squares), :mod:`~dmgplan.robot.timing`
(joint-space timing), :mod:`~dmgplan.robot.joints` (``dmgplan joints``), :mod:`~dmgplan.robot.formats`
(CSV and ROS 2 bags), :mod:`~dmgplan.robot.reach` (``balance --robot``). pinocchio is imported only
when a robot is loaded.
"""
