"""What the planner is given: tray configs and meshes (with units), the gripper model and arm limits, objects."""
