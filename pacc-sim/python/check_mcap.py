#!/usr/bin/env python3
"""Check a pacc-runner MCAP run log with the official Python `mcap` package (PyPI `mcap`).

Usage: python3 check_mcap.py FILE [--expect-channel NAME ...]

Checks that the file has a summary (it was finished), statistics, the `scenario` and
`software` metadata records, that every channel is either JSON with a JSON Schema whose title is
the schema name or protobuf with a FileDescriptorSet schema (Foxglove's well-known types), that
every message decodes with its channel's schema (JSON object; protobuf message of the schema's
type, parsed with the `protobuf` package from the file's own descriptors), that the per-channel
message counts read match the statistics, that log time equals publish time, that `time_s`
(where present) equals the log time, that each JSON channel's first message has exactly the
top-level fields its schema lists, and that every expected channel holds at least one message.
Prints, per channel, the message count and the bytes of message data (uncompressed).
Exits 0 and prints one line per channel on success; exits 1 with one line per failure
otherwise (2 if the `mcap` package is missing or the arguments are wrong).
"""

import argparse
import json
import sys

from log_checks import protobuf_class, report

try:
    import google.protobuf  # noqa: F401 - needed by log_checks.protobuf_class
    from mcap.reader import make_reader
except ImportError:
    print("check_mcap: the Python package `mcap` is missing (pip install mcap protobuf)",
          file=sys.stderr)
    sys.exit(2)

REQUIRED_METADATA = {
    "scenario": ("name", "toml", "seed"),
    "software": ("name", "version"),
}
ENCODINGS = {"json": "jsonschema", "protobuf": "protobuf"}
# Tolerance between a message's `time_s` and its log time (s): well below one 2 ms tick.
TIME_TOLERANCE_S = 1e-6


def check(path, expected_channels):
    """Return (failures, report lines) for the file at `path`."""
    failures = []
    lines = []
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        if summary is None:
            return ["no summary section: the file was not finished"], lines
        stats = summary.statistics
        if stats is None:
            return ["no statistics record in the summary"], lines
        if stats.message_count == 0:
            failures.append("the file holds no message")

        fields = {}
        decoders = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            where = f"channel {channel.topic}"
            expected_schema_encoding = ENCODINGS.get(channel.message_encoding)
            if expected_schema_encoding is None:
                failures.append(f"{where}: message encoding {channel.message_encoding!r}")
                continue
            if schema is None:
                failures.append(f"{where}: no schema")
                continue
            if schema.encoding != expected_schema_encoding:
                failures.append(
                    f"{where}: schema encoding {schema.encoding!r}, "
                    f"expected {expected_schema_encoding!r}"
                )
                continue
            if channel.message_encoding == "protobuf":
                try:
                    decoders[channel.id] = protobuf_class(schema.name, schema.data).FromString
                except Exception as error:  # noqa: BLE001 - a bad schema is a failure
                    failures.append(f"{where}: schema {schema.name}: {error}")
                continue
            try:
                schema_json = json.loads(schema.data)
            except ValueError as error:
                failures.append(f"{where}: schema {schema.name} is not JSON ({error})")
                continue
            fields[channel.id] = set(schema_json.get("properties", {}))
            decoders[channel.id] = json.loads
            title = schema_json.get("title")
            if title != schema.name:
                failures.append(f"{where}: schema title {title!r} differs from name {schema.name!r}")

        metadata = {record.name: record.metadata for record in reader.iter_metadata()}
        for name, keys in REQUIRED_METADATA.items():
            if name not in metadata:
                failures.append(f"metadata record {name!r} missing")
                continue
            for key in keys:
                if key not in metadata[name]:
                    failures.append(f"metadata record {name!r} has no key {key!r}")

        counts = {channel_id: 0 for channel_id in summary.channels}
        sizes = {channel_id: 0 for channel_id in summary.channels}
        first = {}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.id] = counts.get(channel.id, 0) + 1
            sizes[channel.id] = sizes.get(channel.id, 0) + len(message.data)
            where = f"channel {channel.topic}, sequence {message.sequence}"
            if message.log_time != message.publish_time:
                failures.append(f"{where}: log time {message.log_time} != publish time")
            decode = decoders.get(channel.id)
            if decode is None:
                continue
            try:
                value = decode(message.data)
            except Exception as error:  # noqa: BLE001 - any decoding error is a failure
                failures.append(f"{where}: message does not decode with its schema ({error})")
                continue
            if channel.message_encoding == "protobuf":
                first.setdefault(channel.id, {f.name: v for f, v in value.ListFields()})
                continue
            if not isinstance(value, dict):
                failures.append(f"{where}: message is not a JSON object")
                continue
            time_s = value.get("time_s")
            if time_s is not None and abs(time_s - message.log_time * 1e-9) > TIME_TOLERANCE_S:
                failures.append(f"{where}: time_s {time_s} != log time {message.log_time} ns")
            first.setdefault(channel.id, value)

        by_topic = {channel.topic: channel for channel in summary.channels.values()}
        for channel_id, value in first.items():
            listed = fields.get(channel_id)
            if listed is not None and set(value) != listed:
                failures.append(
                    f"channel {summary.channels[channel_id].topic}: message fields "
                    f"{sorted(set(value) ^ listed)} differ from the schema's"
                )
        for channel_id, channel in sorted(summary.channels.items()):
            in_stats = stats.channel_message_counts.get(channel_id, 0)
            if counts[channel_id] != in_stats:
                failures.append(
                    f"channel {channel.topic}: {counts[channel_id]} messages read, "
                    f"{in_stats} in the statistics"
                )
            schema = summary.schemas.get(channel.schema_id)
            lines.append(
                f"{channel.topic:<14} {schema.name if schema else '-':<26} "
                f"{counts[channel_id]:>8} messages, {sizes[channel_id] / 1e6:8.3f} MB, "
                f"{len(first.get(channel_id, {}))} fields"
            )
        for topic in expected_channels:
            if topic not in by_topic:
                failures.append(f"expected channel {topic} is missing")
            elif counts[by_topic[topic].id] == 0:
                failures.append(f"expected channel {topic} has no message")

        software = metadata.get("software", {})
        scenario = metadata.get("scenario", {})
        lines.append(
            f"{stats.message_count} messages, {stats.chunk_count} chunks, "
            f"{(stats.message_end_time - stats.message_start_time) * 1e-9:.3f} s; "
            f"scenario {scenario.get('name', '?')} seed {scenario.get('seed', '?')}; "
            f"{software.get('name', '?')} {software.get('version', '?')}"
        )
    return failures, lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="MCAP file to check")
    parser.add_argument(
        "--expect-channel",
        action="append",
        default=[],
        metavar="NAME",
        help="topic that must hold at least one message (repeatable)",
    )
    args = parser.parse_args()
    return report(
        "check_mcap",
        args.file,
        lambda: check(args.file, args.expect_channel),
        lambda e: f"cannot read the file: {type(e).__name__}: {e}",
    )


if __name__ == "__main__":
    sys.exit(main())
