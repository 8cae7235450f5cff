#!/usr/bin/env python3
"""What a lab would write instead of `imurig-analyze fit`: the same job in Python.

Reads imurig sessions with the `mcap` reader and `mcap-ros2-support`'s decoder, segments them
from the session events (STATIC_BEGIN/END, SPIN_BEGIN/END, trimmed by the analyzer's default
margins: 1 s settle and 0.2 s tail for static windows, 2 s ramp and 0.2 s tail for spins),
computes the references from the gimbal encoder angles of POSE_REACHED exactly as
`imurig_schemas::rig` does (chain from metadata `imurig.rig` `joints`, mounting from
`imurig.imu.<id>`, gravity and latitude from `imurig.site`), and fits `raw = S * ref + b` per
sensor, instrument and range by (unweighted) least squares with numpy, pooling the sessions.

It is meant to be fair and idiomatic, not tuned: one pass per file with
`iter_decoded_messages`, window samples kept in lists while the window is open and reduced
with numpy when it closes.

    python_pipeline.py SESSION.mcap... --out FITS.json

Prints one JSON line with the counts and the wall time; writes the fits to FITS.json.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

EARTH_RATE_RADPS = 7.292115e-5
STATIC_HEAD_S, STATIC_TAIL_S = 1.0, 0.2
SPIN_HEAD_S, SPIN_TAIL_S = 2.0, 0.2
MIN_WINDOW_S = 1.0

KIND_POSE_REACHED = 1
KIND_STATIC_BEGIN, KIND_STATIC_END = 2, 3
KIND_SPIN_BEGIN, KIND_SPIN_END = 4, 5
KIND_RANGE_CHANGE = 6


def rotation(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def sensor_from_world(chain, pose, mounting):
    """sensor_from_fixture * world_from_fixture^T, world_from_fixture = product over the chain."""
    w = np.eye(3)
    for joint in chain:
        angle = pose["encoder"][pose["names"].index(joint)]
        w = w @ rotation(joint, angle)
    return mounting @ w.T


def session_context(reader):
    """Gravity, the vertical Earth rate, the gimbal chain and the sensors (mounting, ranges)
    from a session's metadata records."""
    meta = {m.name: m.metadata for m in reader.iter_metadata()}
    site = meta["imurig.site"]
    g = float(site["gravity_mps2"])
    earth_z = EARTH_RATE_RADPS * math.sin(math.radians(float(site["latitude_deg"])))
    chain = meta["imurig.rig"]["joints"].split(",")
    sensors = {}
    for name, m in meta.items():
        if name.startswith("imurig.imu."):
            sensors[name[len("imurig.imu."):]] = {
                "mounting": np.array([float(v) for v in m["mounting"].split(",")]).reshape(3, 3),
                "accel_range_g": int(m["accel_range_g"]),
                "gyro_range_dps": int(m["gyro_range_dps"]),
            }
    return g, earth_z, chain, sensors


def imu_channels(summary, sensors):
    """(channel, sensor id) of every sensor_msgs/msg/Imu channel of a known sensor. Format 2
    names topics validly for ROS 2 (`/imu/exls3_a`) and keeps the id in the channel metadata
    `imurig.name`; format 1 used `/imu/<id>`."""
    out = []
    for ch in summary.channels.values():
        schema = summary.schemas.get(ch.schema_id)
        sid = ch.metadata.get("imurig.name", ch.topic.rsplit("/", 1)[-1])
        if schema is not None and schema.name == "sensor_msgs/msg/Imu" and sid in sensors:
            out.append((ch, sid))
    return out


def read_session(path, groups):
    """One pass over a file; appends (mean, reference) pairs to `groups`. Returns counts."""
    messages = 0
    windows = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        g, earth_z, chain, sensors = session_context(reader)
        summary = reader.get_summary()
        topic_sid = {ch.topic: sid for ch, sid in imu_channels(summary, sensors)}
        topics = ["/session/events"] + sorted(topic_sid)
        pose = None
        open_windows = {}  # "static" / "spin" -> window dict

        def close(kind, end_ns):
            nonlocal windows
            w = open_windows.pop(kind, None)
            if w is None:
                return
            head, tail = (STATIC_HEAD_S, STATIC_TAIL_S) if kind == "static" else (SPIN_HEAD_S, SPIN_TAIL_S)
            lo = w["begin_ns"] + head * 1e9
            hi = end_ns - tail * 1e9
            if (hi - lo) < MIN_WINDOW_S * 1e9 or w["pose"] is None:
                return
            for sid, rows in w["samples"].items():
                a = np.asarray(rows)
                a = a[(a[:, 0] >= lo) & (a[:, 0] <= hi)]
                if len(a) < 2:
                    continue
                windows += 1
                mean = a[:, 1:].mean(axis=0)
                sfw = sensor_from_world(chain, w["pose"], sensors[sid]["mounting"])
                rate = np.array([0.0, 0.0, w["rate"] + earth_z])
                gyro_key = (sid, "gyroscope", f'{w["ranges"][sid][1]}dps')
                groups.setdefault(gyro_key, []).append((mean[3:], sfw @ rate))
                if kind == "static":
                    accel_key = (sid, "accelerometer", f'{w["ranges"][sid][0]}g')
                    groups.setdefault(accel_key, []).append((mean[:3], sfw @ np.array([0.0, 0.0, g])))

        for _schema, channel, message, msg in reader.iter_decoded_messages(topics=topics):
            messages += 1
            if channel.topic == "/session/events":
                # The message's log time: the IMU samples are windowed by log time too (format 2
                # logs epoch times; header stamps stay on the session clock).
                t = message.log_time
                if msg.kind == KIND_POSE_REACHED:
                    pose = {"names": list(msg.joint_names), "encoder": list(msg.encoder_angles_rad)}
                elif msg.kind in (KIND_STATIC_BEGIN, KIND_SPIN_BEGIN):
                    kind = "static" if msg.kind == KIND_STATIC_BEGIN else "spin"
                    open_windows[kind] = {
                        "begin_ns": t,
                        "pose": pose,
                        "rate": msg.spin_rate_radps if kind == "spin" else 0.0,
                        "ranges": {s: (v["accel_range_g"], v["gyro_range_dps"]) for s, v in sensors.items()},
                        "samples": {},
                    }
                elif msg.kind == KIND_STATIC_END:
                    close("static", t)
                elif msg.kind == KIND_SPIN_END:
                    close("spin", t)
                elif msg.kind == KIND_RANGE_CHANGE:
                    for sid, v in sensors.items():
                        if msg.sensor_id in ("", sid):
                            if msg.accel_range_g:
                                v["accel_range_g"] = msg.accel_range_g
                            if msg.gyro_range_dps:
                                v["gyro_range_dps"] = msg.gyro_range_dps
                continue
            if not open_windows:
                continue
            sid = topic_sid[channel.topic]
            a, w = msg.linear_acceleration, msg.angular_velocity
            row = (message.log_time, a.x, a.y, a.z, w.x, w.y, w.z)
            for win in open_windows.values():
                win["samples"].setdefault(sid, []).append(row)
    return messages, windows


def fit(pairs):
    """Least squares of raw = S * ref + b over the window means."""
    means = np.array([m for m, _ in pairs])
    refs = np.array([r for _, r in pairs])
    design = np.hstack([refs, np.ones((len(refs), 1))])
    x, *_ = np.linalg.lstsq(design, means, rcond=None)
    residual = means - design @ x
    return {
        "S": x[:3].T.tolist(),
        "b": x[3].tolist(),
        "windows": len(pairs),
        "residual_rms": float(np.sqrt(np.mean(residual**2))),
    }


def cli(read, doc):
    """The command line both pipelines share: `read(path, groups)` fills the window groups."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("sessions", nargs="+")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    t0 = time.perf_counter()
    groups = {}
    messages = windows = 0
    for path in args.sessions:
        m, w = read(path, groups)
        messages += m
        windows += w
    fits = {}
    for (sid, instrument, rng), pairs in sorted(groups.items()):
        if len(pairs) >= 4:
            fits[f"{sid}/{instrument}/{rng}"] = fit(pairs)
    wall = time.perf_counter() - t0
    with open(args.out, "w") as f:
        json.dump(fits, f, indent=1)
    print(json.dumps({"files": len(args.sessions), "messages": messages, "windows": windows,
                      "fits": len(fits), "wall_s": round(wall, 3),
                      "messages_per_s": round(messages / wall, 1)}))
    return 0


def main():
    return cli(read_session, __doc__)


if __name__ == "__main__":
    sys.exit(main())
