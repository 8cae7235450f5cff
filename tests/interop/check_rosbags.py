#!/usr/bin/env python3
"""Open an imurig session with the independent `rosbags` reader (the raw .mcap as a rosbag2
storage file; no metadata.yaml needed), decode every message with the types the file itself
carries, and check that it is a valid ROS 2 bag: topic names by the ROS 2 rules, parsable
`offered_qos_profiles` on every connection, log times in Unix epoch nanoseconds.

Usage: check_rosbags.py SESSION.mcap EXPECTED.json
Prints one line per failure and a summary line `N passed, M failed`; exits 1 on any failure.
"""

import json
import re
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability

# A fully qualified ROS 2 topic name (see check.py).
ROS2_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*(?<!_))+")


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    session, expected_path = Path(sys.argv[1]), sys.argv[2]
    with open(expected_path, encoding="utf-8") as f:
        expected = json.load(f)
    start_ns = expected["start_time_ns"]
    failures = []
    passed = 0

    def check(name, ok, detail=""):
        nonlocal passed
        if ok:
            passed += 1
        else:
            failures.append(f"{name}: {detail}")

    with AnyReader([session]) as reader:
        topics = {c.topic: c for c in reader.connections}
        check(
            "topics",
            sorted(topics) == sorted({m["topic"] for m in expected["messages"]}),
            f"got {sorted(topics)}",
        )
        for topic, conn in topics.items():
            check(
                f"{topic}: ROS 2 name",
                ROS2_TOPIC.fullmatch(topic) is not None and "__" not in topic,
                "not a valid ROS 2 topic name",
            )
            qos = conn.ext.offered_qos_profiles
            check(
                f"{topic}: QoS",
                len(qos) == 1
                and qos[0].reliability == QosReliability.RELIABLE
                and qos[0].durability == QosDurability.VOLATILE,
                f"got {qos!r}",
            )
        decoded = []
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            decoded.append((conn.topic, timestamp, msg))
        check(
            "message count",
            len(decoded) == len(expected["messages"]),
            f"expected {len(expected['messages'])}, got {len(decoded)}",
        )
        got = sorted((t, ts) for t, ts, _ in decoded)
        want = sorted((m["topic"], m["log_time"]) for m in expected["messages"])
        check("topics and log times", got == want, f"got {got[:3]}..., expected {want[:3]}...")
        check(
            "epoch log times",
            all(ts >= start_ns for _, ts, _ in decoded) and reader.start_time >= start_ns,
            f"bag starts at {reader.start_time}, session at {start_ns}",
        )
        # The sensor id (`exls3-a`) stays in header.frame_id while the topic has the token.
        frame_ids = {
            m["topic"]: m["fields"]["header"]["frame_id"]
            for m in expected["messages"]
            if m["type"] == "sensor_msgs/msg/Imu"
        }
        for topic, _, msg in decoded:
            if topic in frame_ids:
                check(
                    f"{topic}: frame_id",
                    msg.header.frame_id == frame_ids[topic],
                    f"got {msg.header.frame_id!r}",
                )

    for failure in failures:
        print(f"FAIL {failure}")
    print(f"rosbags: {passed} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
