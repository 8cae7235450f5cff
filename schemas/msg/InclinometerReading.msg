# One reading of a two-axis inclinometer.
# header.stamp: device clock when the device has one, else the host receive time.
# header.frame_id: the inclinometer's name in the rig configuration ("fork", "base").
std_msgs/Header header
# Rotation about the device x axis (roll), radians. NaN when x_valid is false.
float64 angle_x_rad
# Rotation about the device y axis (pitch), radians. NaN when y_valid is false.
float64 angle_y_rad
# False when the axis is outside the device's measuring range (e.g. near 90 deg).
bool x_valid
bool y_valid
# Device temperature in deg C; NaN when the device gives none.
float64 temperature_c
# The line exactly as received, without the line terminator.
string raw_line
