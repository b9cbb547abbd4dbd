"""From targets to motion: in-hand paths, WB Algorithm 1, timing, the wrench profile, the Planner and batches."""
