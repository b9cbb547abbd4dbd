"""Geometry without physics: arcs of orientations, gripper frames, planar regions, kernels, procedural plates."""
