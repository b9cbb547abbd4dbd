"""Tray gaits: slide sequences that keep both arms within their limits (the MG pruning rule on the tray's grasp MDP)."""
