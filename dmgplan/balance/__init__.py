"""WB Problem 1: target grasps that balance the two arms' wrenches (weights, cost, problem, solvers, angles, tie-break)."""
