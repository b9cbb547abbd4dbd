"""The COM from two wrist force-torque sensors: logs (CSV, ROS bags), the sensors' mounting, the observation model,
the Kalman filter (WB eq. 12-14), a simulator."""
