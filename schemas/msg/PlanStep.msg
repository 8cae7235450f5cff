# One step of the calibration plan, published when the step starts.
# Total steps in the plan, and this step's index (0-based).
uint32 index
uint32 count
# "home", "pose", "static", "spin", "range" or "chamber" (set the temperature chamber and
# wait until the IMUs settle: name the set point, dwell_s the settling window).
string kind
# Pose name or a short description.
string name
# Gimbal joint names in chain order and the commanded angles, radians.
string[] joint_names
float64[] target_angles_rad
# Commanded Z rate, rad/s, signed; 0 when not a spin.
float64 spin_rate_radps
# Planned dwell (static window or steady spin), seconds.
float64 dwell_s
# Ranges in force for this step (0 = unchanged / not applicable).
uint16 accel_range_g
uint16 gyro_range_dps
