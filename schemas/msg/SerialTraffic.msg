# Bytes exchanged with one device, for diagnosis.
uint8 DIRECTION_TX=0
uint8 DIRECTION_RX=1
# Host time at which the bytes were sent or received.
builtin_interfaces/Time stamp
# Device name in the rig configuration ("drives_xy", "drive_z", "incl_fork", "imu0", ...).
string device
uint8 direction
uint8[] data
