"""The colours of every picture dmgplan makes: matplotlib figures (:mod:`dmgplan.viz`) and 3-D exports (GLB).

Hex strings, so that a figure and a GLB scene of the same DMG colour its components alike.
"""

GRIPPER_COLORS = {1: "#1f77b4", 2: "#ff7f0e"}
"""Gripper 1 blue, gripper 2 orange."""

COMPONENT_COLORS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#d62728",
                    "#1f77b4", "#ff7f0e"]
"""One colour per DMG component, cycled."""

VIOLATION_COLOR = "#d62728"
"""Samples that break a limit."""

PENALISED_COLOR = "#d62728"
"""DMG edges penalised by an obstacle."""
