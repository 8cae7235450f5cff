# One step the recorder took. Every step of a session is marked by one of these.
uint8 KIND_SESSION_BEGIN=0
uint8 KIND_POSE_REACHED=1
uint8 KIND_STATIC_BEGIN=2
uint8 KIND_STATIC_END=3
uint8 KIND_SPIN_BEGIN=4
uint8 KIND_SPIN_END=5
uint8 KIND_RANGE_CHANGE=6
uint8 KIND_FAULT=7
uint8 KIND_NOTE=8
uint8 KIND_SESSION_END=9
# Host time of the event (same clock as MCAP log time).
builtin_interfaces/Time stamp
uint8 kind
# Index of the plan step this event belongs to (see PlanStep.index).
uint32 step_index
# Name of the pose (e.g. "Z+", "X-", "tilt-45-a"); empty when not applicable.
string pose_name
# Gimbal joint names in chain order, and the angles below in the same order.
string[] joint_names
# Commanded gimbal angles, radians.
float64[] target_angles_rad
# Achieved gimbal angles from the encoders, radians.
float64[] encoder_angles_rad
# Fork inclinometer reading (x, y) at the pose, radians; NaN where it cannot read.
float64[] inclinometer_angles_rad
# Commanded Z rate, rad/s, signed (direction); 0 for static steps.
float64 spin_rate_radps
# For RANGE_CHANGE: the sensor concerned ("" = every IMU) and the new ranges
# (0 = that instrument unchanged). Ranges are device settings, named in g and deg/s.
string sensor_id
uint16 accel_range_g
uint16 gyro_range_dps
# Free text: fault reason, operator note, details.
string message
