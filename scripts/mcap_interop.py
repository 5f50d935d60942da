"""Reads an MCAP file of ours with the readers rosbag2's users have: the Python `mcap` library and its
ROS 2 decoder (`mcap-ros2-support`, which decodes CDR from the schema text in the file alone).

Usage: mcap_interop.py FILE [SPEC]. Decodes every message of every CDR channel and parses every JSON one;
prints one JSON object: {"channels": {topic: {"schema", "encoding", "messages"}}, "decoded": N}. With SPEC
(JSON: {topic: [the fields of each message, in order]}), also compares every decoded message with its
fields (float32 fields to float32 precision) and exits 1 on the first difference.
"""
import json
import math
import struct
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def same(want, got, where):
    """Raises on the first field of `got` (a decoded ROS message) that differs from `want` (JSON)."""
    if isinstance(want, dict):
        for k, v in want.items():
            if not hasattr(got, k):
                raise AssertionError(f"{where}: no field `{k}` in the decoded message")
            same(v, getattr(got, k), f"{where}.{k}")
    elif isinstance(want, list):
        got = list(got)
        if len(want) != len(got):
            raise AssertionError(f"{where}: {len(got)} elements, expected {len(want)}")
        for i, (a, b) in enumerate(zip(want, got)):
            same(a, b, f"{where}[{i}]")
    elif isinstance(want, float) or isinstance(got, float):
        if not (want == got or f32(want) == f32(got) or math.isclose(want, got, rel_tol=1e-12)):
            raise AssertionError(f"{where}: {got!r}, expected {want!r}")
    elif want != got:
        raise AssertionError(f"{where}: {got!r}, expected {want!r}")


def main():
    path = sys.argv[1]
    spec = json.load(open(sys.argv[2])) if len(sys.argv) > 2 else None
    channels = {}
    decoded = 0
    seen = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for ch in summary.channels.values():
            schema = summary.schemas.get(ch.schema_id)
            channels[ch.topic] = {
                "schema": schema.name if schema else None,
                "encoding": ch.message_encoding,
                "messages": summary.statistics.channel_message_counts.get(ch.id, 0),
            }
        cdr = [c.topic for c in summary.channels.values() if c.message_encoding == "cdr"]
        for schema, channel, message, ros in reader.iter_decoded_messages(topics=cdr, log_time_order=False):
            decoded += 1
            if spec is not None and channel.topic in spec:
                i = seen.get(channel.topic, 0)
                seen[channel.topic] = i + 1
                want = spec[channel.topic]
                if i >= len(want):
                    raise AssertionError(f"{channel.topic}: more messages than the {len(want)} expected")
                same(want[i], ros, f"{channel.topic}#{i}")
        for _, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                json.loads(message.data)
    if spec is not None:
        for topic, want in spec.items():
            if seen.get(topic, 0) != len(want):
                raise AssertionError(f"{topic}: {seen.get(topic, 0)} messages decoded, expected {len(want)}")
    print(json.dumps({"channels": channels, "decoded": decoded}, sort_keys=True))


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"mcap_interop: {e}", file=sys.stderr)
        sys.exit(1)
