"""The COM from two wrist force-torque sensors: logs, the observation model, the Kalman filter (WB eq. 12-14), a simulator."""
