#!/usr/bin/env python3
"""Open an imurig session with the Python `mcap` reader and `mcap-ros2-support`, decode every
message on every topic and compare each field, the metadata and the attachments with the
expected values written by `schemas/examples/write_sample_session.rs`.

Usage: check.py SESSION.mcap EXPECTED.json
Prints one line per failure and a summary line `N passed, M failed`; exits 1 on any failure.
"""

import json
import math
import re
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


# A fully qualified ROS 2 topic name: tokens of letters, digits and `_`, not starting with a
# digit, not ending with `_`, separated by single slashes (`__` is checked apart).
ROS2_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*(?<!_))+")


def plain(value):
    """Turn a decoded ROS 2 message (dynamic classes with __slots__) into dicts and lists."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays, if a decoder returns them
        return plain(value.tolist())
    slots = getattr(type(value), "__slots__", None)
    if slots:
        return {name: plain(getattr(value, name)) for name in slots}
    if hasattr(value, "__dict__"):
        return {k: plain(v) for k, v in vars(value).items() if not k.startswith("_")}
    raise TypeError(f"cannot convert {type(value)!r}")


def diff(expected, got, path=""):
    """Yield one message per difference. Floats must be bit-identical (same f64)."""
    if isinstance(expected, dict):
        if not isinstance(got, dict):
            yield f"{path}: expected a message, got {got!r}"
            return
        for key, exp in expected.items():
            if key not in got:
                yield f"{path}.{key}: missing"
            else:
                yield from diff(exp, got[key], f"{path}.{key}")
        for key in got:
            if key not in expected:
                yield f"{path}.{key}: unexpected field"
    elif isinstance(expected, list):
        if not isinstance(got, list) or len(got) != len(expected):
            yield f"{path}: expected {expected!r}, got {got!r}"
            return
        for i, (e, g) in enumerate(zip(expected, got)):
            yield from diff(e, g, f"{path}[{i}]")
    elif isinstance(expected, bool) or isinstance(got, bool):
        if expected != got or type(expected) is not type(got):
            yield f"{path}: expected {expected!r}, got {got!r}"
    elif isinstance(expected, float) or isinstance(got, float):
        if not (float(expected) == float(got) or (math.isnan(expected) and math.isnan(got))):
            yield f"{path}: expected {expected!r}, got {got!r}"
    elif expected != got:
        yield f"{path}: expected {expected!r}, got {got!r}"


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    session_path, expected_path = sys.argv[1], sys.argv[2]
    with open(expected_path, encoding="utf-8") as f:
        expected = json.load(f)

    passed = 0
    failures = []

    def check(name, problems):
        nonlocal passed
        problems = list(problems)
        if problems:
            failures.extend(f"{name}: {p}" for p in problems)
        else:
            passed += 1

    with open(session_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        check("header.profile", diff(expected["profile"], header.profile))

        summary = reader.get_summary()
        encodings = set()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            encodings.add((channel.message_encoding, schema.encoding))
        check("encodings", diff([["cdr", "ros2msg"]], [list(e) for e in sorted(encodings)]))

        # Format 2.0: ROS 2 topic names, QoS and the original names in the channel metadata.
        got_channels = {c.topic: dict(c.metadata) for c in summary.channels.values()}
        check("channel metadata", diff(expected["channels"], got_channels))
        check("ROS 2 topic names", (f"{t!r} is not a ROS 2 name" for t in got_channels if not ROS2_TOPIC.fullmatch(t) or "__" in t))
        stats = summary.statistics
        check(
            "epoch log times",
            []
            if stats.message_start_time >= expected["start_time_ns"]
            else [f"first log time {stats.message_start_time} before the session start"],
        )

        got_messages = []
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            got_messages.append(
                {
                    "topic": channel.topic,
                    "type": schema.name,
                    "log_time": message.log_time,
                    "sequence": message.sequence,
                    "fields": plain(decoded),
                }
            )
        exp_messages = expected["messages"]
        if len(got_messages) != len(exp_messages):
            failures.append(f"messages: expected {len(exp_messages)}, got {len(got_messages)}")
        for i, (exp, got) in enumerate(zip(exp_messages, got_messages)):
            check(f"message {i} ({exp['topic']})", diff(exp, got))

        got_metadata = {}
        for record in reader.iter_metadata():
            got_metadata[record.name] = dict(record.metadata)
        check("metadata", diff(expected["metadata"], got_metadata))

        got_attachments = [
            {"name": a.name, "media_type": a.media_type, "text": bytes(a.data).decode("utf-8")}
            for a in reader.iter_attachments()
        ]
        check("attachments", diff(expected["attachments"], got_attachments))

    for failure in failures:
        print(f"FAIL {failure}")
    print(f"{passed} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
