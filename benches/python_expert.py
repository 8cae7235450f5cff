#!/usr/bin/env python3
"""The same job as `python_pipeline.py`, written the way a Python expert would: a fair anchor.

Differences from the idiomatic pipeline (same windows, references and least squares, taken
from it):
- raw messages (`iter_messages`, `log_time_order=False`): no decoder objects, no ordering
  heap;
- the `sensor_msgs/msg/Imu` payloads of one channel share one layout (the frame id is the
  same in every message), so they are decoded in bulk with numpy at fixed offsets found from
  the first message (checked against `mcap-ros2-support`'s decoder on it);
- decoded samples are kept as float arrays (48 bytes per sample, about 0.7 GB for a 15-min
  session of 16 IMUs at 1 kHz; the idiomatic pipeline keeps only open windows' samples);
- windows are cut with `numpy.searchsorted` on each channel's sorted log times and reduced
  with vectorized means.
Only the (few) event messages go through the ROS 2 decoder.

    python_expert.py SESSION.mcap... --out FITS.json

Prints one JSON line with the counts and the wall time; writes the fits to FITS.json.
"""

from array import array
import struct
import sys

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from python_pipeline import (
    KIND_POSE_REACHED, KIND_RANGE_CHANGE, KIND_SPIN_BEGIN, KIND_SPIN_END,
    KIND_STATIC_BEGIN, KIND_STATIC_END, MIN_WINDOW_S, SPIN_HEAD_S, SPIN_TAIL_S, STATIC_HEAD_S,
    STATIC_TAIL_S, cli, sensor_from_world, session_context,
)
from python_pipeline import imu_channels as imu_channel_list

EVENTS_TOPIC = "/session/events"
# Payloads decoded per numpy call (bounds the bytes held before decoding).
BATCH = 65536


def imu_offsets(data):
    """Byte offsets of angular_velocity and linear_acceleration in one Imu CDR payload."""
    (frame_len,) = struct.unpack_from("<I", data, 4 + 8)
    rel = 8 + 4 + frame_len  # stamp, string length, string (with its NUL), from the origin
    rel = (rel + 7) & ~7  # the quaternion's doubles are 8-aligned (origin after 4-byte header)
    orientation = 4 + rel
    gyro = orientation + 32 + 72  # after orientation (4 f64) and its covariance (9 f64)
    accel = gyro + 24 + 72
    return gyro, accel


def bulk_decode(payloads, check):
    """(n, 6) accel + gyro from same-layout Imu payloads; the first is checked with `check`."""
    gyro_off, accel_off = imu_offsets(payloads[0])
    size = len(payloads[0])
    if any(len(p) != size for p in payloads):
        raise ValueError("Imu payloads of one channel differ in size")
    raw = np.frombuffer(b"".join(payloads), dtype=np.uint8).reshape(len(payloads), size)
    accel = raw[:, accel_off:accel_off + 24].copy().view("<f8")
    gyro = raw[:, gyro_off:gyro_off + 24].copy().view("<f8")
    first = check(payloads[0])
    a, w = first.linear_acceleration, first.angular_velocity
    if not (np.allclose(accel[0], [a.x, a.y, a.z], rtol=0, atol=0)
            and np.allclose(gyro[0], [w.x, w.y, w.z], rtol=0, atol=0)):
        raise ValueError("fixed-offset Imu decode disagrees with mcap-ros2-support")
    return np.hstack([accel, gyro])


def read_session(path, groups):
    """One pass over a file; appends (mean, reference) pairs to `groups`. Returns counts."""
    factory = DecoderFactory()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        g, earth_z, chain, sensors = session_context(reader)
        imu_channels = {ch.id: sid for ch, sid in imu_channel_list(summary, sensors)}
        events_schema = None
        imu_schema = None
        times = {cid: array("q") for cid in imu_channels}
        pending = {cid: [] for cid in imu_channels}
        decoded = {cid: [] for cid in imu_channels}
        events = []
        messages = 0

        def flush(cid):
            decoded[cid].append(bulk_decode(pending[cid], factory.decoder_for("cdr", imu_schema)))
            pending[cid] = []

        for schema, channel, message in reader.iter_messages(log_time_order=False):
            cid = channel.id
            if cid in imu_channels:
                imu_schema = schema
                times[cid].append(message.log_time)
                pending[cid].append(message.data)
                if len(pending[cid]) == BATCH:
                    flush(cid)
                messages += 1
            elif channel.topic == EVENTS_TOPIC:
                events_schema = schema
                events.append((message.log_time, message.data))
                messages += 1
        decode_event = factory.decoder_for("cdr", events_schema)
        samples = {}
        for cid, sid in imu_channels.items():
            if pending[cid]:
                flush(cid)
            if not decoded[cid]:
                continue
            t = np.frombuffer(times[cid], dtype=np.int64)
            order = np.argsort(t, kind="stable")
            samples[sid] = (t[order], np.vstack(decoded[cid])[order])
    windows = cut_windows([(t, decode_event(e)) for t, e in events], samples, sensors, chain,
                          g, earth_z, groups)
    return messages, windows


def cut_windows(events, samples, sensors, chain, g, earth_z, groups):
    """Windows from the (log time, event) pairs in time order, reduced with searchsorted and
    means (windows by log time, like the samples)."""
    events.sort(key=lambda te: te[0])
    ranges = {sid: [v["accel_range_g"], v["gyro_range_dps"]] for sid, v in sensors.items()}
    pose, open_windows, windows = None, {}, 0
    for t, e in events:
        if e.kind == KIND_POSE_REACHED:
            pose = {"names": list(e.joint_names), "encoder": list(e.encoder_angles_rad)}
        elif e.kind in (KIND_STATIC_BEGIN, KIND_SPIN_BEGIN):
            kind = "static" if e.kind == KIND_STATIC_BEGIN else "spin"
            open_windows[kind] = (t, pose, e.spin_rate_radps if kind == "spin" else 0.0,
                                  {s: tuple(r) for s, r in ranges.items()})
        elif e.kind in (KIND_STATIC_END, KIND_SPIN_END):
            kind = "static" if e.kind == KIND_STATIC_END else "spin"
            w = open_windows.pop(kind, None)
            if w is None or w[1] is None:
                continue
            begin, wpose, rate, wranges = w
            head, tail = (STATIC_HEAD_S, STATIC_TAIL_S) if kind == "static" else (SPIN_HEAD_S, SPIN_TAIL_S)
            lo, hi = begin + head * 1e9, t - tail * 1e9
            if hi - lo < MIN_WINDOW_S * 1e9:
                continue
            for sid, (ts, values) in samples.items():
                i = np.searchsorted(ts, lo, side="left")
                j = np.searchsorted(ts, hi, side="right")
                if j - i < 2:
                    continue
                windows += 1
                mean = values[i:j].mean(axis=0)
                sfw = sensor_from_world(chain, wpose, sensors[sid]["mounting"])
                gyro_key = (sid, "gyroscope", f"{wranges[sid][1]}dps")
                groups.setdefault(gyro_key, []).append((mean[3:], sfw @ np.array([0.0, 0.0, rate + earth_z])))
                if kind == "static":
                    accel_key = (sid, "accelerometer", f"{wranges[sid][0]}g")
                    groups.setdefault(accel_key, []).append((mean[:3], sfw @ np.array([0.0, 0.0, g])))
        elif e.kind == KIND_RANGE_CHANGE:
            for sid, r in ranges.items():
                if e.sensor_id in ("", sid):
                    if e.accel_range_g:
                        r[0] = e.accel_range_g
                    if e.gyro_range_dps:
                        r[1] = e.gyro_range_dps
    return windows


def main():
    return cli(read_session, __doc__)


if __name__ == "__main__":
    sys.exit(main())
