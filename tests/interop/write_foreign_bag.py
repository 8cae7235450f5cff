#!/usr/bin/env python3
"""Write a ROS 2 bag that imurig did not write: a rosbag2 directory (metadata.yaml + MCAP)
by the `rosbags` writer, with `sensor_msgs/msg/Imu` on `/camera/imu` and no imurig metadata.

The IMU is held still in fourteen poses (each axis up and down, and the eight corners up; 4 s
each at 200 Hz, 1 s of turning between poses), as a hand calibration would be done. Its accelerometer has a known scale and
bias, so the fit can be checked: raw = diag(S) * (R^T g) + b, plus a little noise (seeded).

Usage: write_foreign_bag.py OUT_DIR TRUTH.json
"""

import json
import math
import random
import sys
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

G = 9.80665
RATE_HZ = 200.0
STATIC_S = 4.0
TURN_S = 1.0
SCALE = [1.02, 0.985, 1.01]
BIAS = [0.15, -0.08, 0.2]
START_NS = 1_765_000_000_000_000_000  # 2025-12-06, an epoch time like any recorded bag's
TOPIC = "/camera/imu"

# Gravity in the sensor frame for the poses: +x, -x, +y, -y, +z, -z up, then the corners.
C = G / math.sqrt(3.0)
POSES = [
    (G, 0.0, 0.0),
    (-G, 0.0, 0.0),
    (0.0, G, 0.0),
    (0.0, -G, 0.0),
    (0.0, 0.0, G),
    (0.0, 0.0, -G),
] + [(sx * C, sy * C, sz * C) for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]


def samples():
    """(t_ns, accel, gyro) for the whole recording: static poses joined by turns."""
    rng = random.Random(7)
    dt = 1.0 / RATE_HZ
    t = 0.0
    for i, pose in enumerate(POSES):
        for _ in range(int(STATIC_S * RATE_HZ)):
            acc = [SCALE[k] * pose[k] + BIAS[k] + rng.gauss(0.0, 0.01) for k in range(3)]
            gyr = [rng.gauss(0.0, 0.002) for _ in range(3)]
            yield t, acc, gyr
            t += dt
        if i + 1 == len(POSES):
            break
        nxt = POSES[i + 1]
        n = int(TURN_S * RATE_HZ)
        for j in range(n):
            # A quarter or half turn: the vector swings from one pose to the next and the
            # gyro reads a rate of about pi/2 rad/s, far from rest.
            a = (j + 0.5) / n
            v = [(1 - a) * pose[k] + a * nxt[k] for k in range(3)]
            norm = math.sqrt(sum(x * x for x in v)) or 1.0
            acc = [SCALE[k] * v[k] * G / norm + BIAS[k] for k in range(3)]
            gyr = [1.6, -1.2, 0.9]
            yield t, acc, gyr
            t += dt


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, truth_path = Path(sys.argv[1]), Path(sys.argv[2])
    store = get_typestore(Stores.ROS2_HUMBLE)
    Imu = store.types["sensor_msgs/msg/Imu"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    Vector3 = store.types["geometry_msgs/msg/Vector3"]
    Quaternion = store.types["geometry_msgs/msg/Quaternion"]
    import numpy as np

    count = 0
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(TOPIC, Imu.__msgtype__, typestore=store)
        for t, acc, gyr in samples():
            ns = START_NS + int(round(t * 1e9))
            msg = Imu(
                header=Header(
                    stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                    frame_id="camera_imu_optical_frame",
                ),
                orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=np.array([-1.0] + [0.0] * 8),
                angular_velocity=Vector3(x=gyr[0], y=gyr[1], z=gyr[2]),
                angular_velocity_covariance=np.zeros(9),
                linear_acceleration=Vector3(x=acc[0], y=acc[1], z=acc[2]),
                linear_acceleration_covariance=np.zeros(9),
            )
            writer.write(conn, ns, store.serialize_cdr(msg, Imu.__msgtype__))
            count += 1
    truth_path.write_text(
        json.dumps({"topic": TOPIC, "scale": SCALE, "bias": BIAS, "messages": count}, indent=1)
    )
    print(f"wrote {count} messages on {TOPIC} to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
