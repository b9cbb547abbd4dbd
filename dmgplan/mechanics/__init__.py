"""The wrench model of two rigid grasps on a tray (WB eq. 1-9), in one place."""
