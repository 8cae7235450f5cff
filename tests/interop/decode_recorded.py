#!/usr/bin/env python3
"""Decode every message of a session written by the recorder with the Python `mcap` reader and
`mcap-ros2-support`, and print per-topic message counts, metadata names and attachment names
as JSON (the Rust test `tests/tests/record_interop.rs` compares them with its own reader).

Usage: decode_recorded.py SESSION.mcap
Exits 1 when a message does not decode or the counts disagree with the file's statistics.
"""

import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main(path):
    counts = {}
    checks = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if schema.name == "sensor_msgs/msg/Imu":
                a = decoded.linear_acceleration
                if not all(math.isfinite(v) for v in (a.x, a.y, a.z)):
                    print(f"non-finite acceleration on {channel.topic}", file=sys.stderr)
                    return 1
                # Format 2.0: the topic holds the ROS 2 token, the channel metadata the id.
                sensor_id = channel.metadata.get("imurig.name", channel.topic.split("/")[2])
                if decoded.header.frame_id != sensor_id:
                    print(f"frame_id {decoded.header.frame_id!r} on {channel.topic}", file=sys.stderr)
                    return 1
                checks += 1
        metadata = sorted(m.name for m in reader.iter_metadata())
        attachments = sorted(a.name for a in reader.iter_attachments())
    stats = summary.statistics.channel_message_counts
    by_topic = {summary.channels[cid].topic: n for cid, n in stats.items()}
    if by_topic != counts:
        print(f"decoded counts {counts} differ from statistics {by_topic}", file=sys.stderr)
        return 1
    json.dump(
        {"counts": counts, "metadata": metadata, "attachments": attachments, "imu_checked": checks},
        sys.stdout,
        sort_keys=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
