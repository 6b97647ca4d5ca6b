#!/usr/bin/env python3
"""A minimal Foxglove WebSocket client that checks a pacc-runner live view.

Usage: python3 check_live.py --port P [--expect-channel NAME ...] [--timeout S]

Connects to ws://127.0.0.1:P with the `foxglove.sdk.v1` subprotocol (retrying until the server
is up or the timeout passes), reads the server's `serverInfo` and `advertise` messages,
subscribes to every advertised channel and reads message data until each expected channel (all
advertised channels if none is given) has delivered a message. Every message is decoded with
the schema the server advertised: JSON channels must hold a JSON object whose top-level fields
are those of its JSON Schema, protobuf channels must parse with the advertised
FileDescriptorSet (base64) as the advertised message type, and `/robot` must hold entities.
Meanwhile, a client that offers only the legacy `foxglove.websocket.v1` subprotocol must be refused
with HTTP 400 (the server accepts `foxglove.sdk.v1` and `foxglove.sdk.v1.1` only).
Exits 0 with one line per channel, 1 with one line per failure (2: a package is missing).
"""

import argparse
import base64
import json
import struct
import sys
import time

from log_checks import protobuf_class, report

try:
    import google.protobuf  # noqa: F401 - needed by log_checks.protobuf_class
    from websockets.sync.client import connect
except ImportError as error:
    print(f"check_live: missing Python package ({error}); pip install websockets protobuf",
          file=sys.stderr)
    sys.exit(2)

SUBPROTOCOL = "foxglove.sdk.v1"
# The subprotocol of older clients (Foxglove Studio before the SDK, Lichtblick): the SDK's
# server refuses it with HTTP 400, as docs/foxglove.md says.
LEGACY_SUBPROTOCOL = "foxglove.websocket.v1"
MESSAGE_DATA = 0x01
TIME = 0x02


def decoder(channel):
    """A function that decodes one message of `channel` and returns (fields, failure)."""
    encoding = channel["encoding"]
    if encoding == "json":
        listed = set(json.loads(channel["schema"]).get("properties", {}))

        def decode_json(data):
            value = json.loads(data)
            if not isinstance(value, dict):
                return None, "not a JSON object"
            if set(value) != listed:
                return None, f"fields {sorted(set(value) ^ listed)} differ from the schema's"
            return sorted(value), None

        return decode_json
    if encoding == "protobuf":
        cls = protobuf_class(channel["schemaName"], base64.b64decode(channel["schema"]))

        def decode_protobuf(data):
            message = cls.FromString(data)
            fields = sorted(f.name for f, _ in message.ListFields())
            if channel["topic"] == "/robot" and not list(message.entities):
                return None, "no entity"
            return fields, None

        return decode_protobuf
    raise ValueError(f"{channel['topic']}: unexpected encoding {encoding!r}")


def connect_with_retry(url, timeout_s):
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return connect(url, subprotocols=[SUBPROTOCOL], open_timeout=5, max_size=None)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def check(port, expected, timeout_s):
    failures, lines = [], []
    url = f"ws://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout_s
    with connect_with_retry(url, timeout_s) as ws:
        if ws.subprotocol != SUBPROTOCOL:
            return [f"subprotocol {ws.subprotocol!r}, expected {SUBPROTOCOL!r}"], lines
        # While the server is surely up: an older client is refused at the handshake.
        failures.extend(check_legacy_refused(url))
        channels = {}
        server_info = None
        # Text messages until the advertisement.
        while not channels:
            message = ws.recv(timeout=max(deadline - time.monotonic(), 0.1))
            if isinstance(message, bytes):
                continue
            op = json.loads(message)
            if op.get("op") == "serverInfo":
                server_info = op
            elif op.get("op") == "advertise":
                channels = {c["id"]: c for c in op["channels"]}
        if server_info is None:
            failures.append("no serverInfo before the advertisement")
        topics = {c["topic"] for c in channels.values()}
        wanted = set(expected) if expected else topics
        for topic in sorted(wanted - topics):
            failures.append(f"channel {topic} is not advertised")
        subscriptions = {}
        for sub_id, channel in enumerate(channels.values(), start=1):
            subscriptions[sub_id] = (channel, decoder(channel))
        ws.send(json.dumps({
            "op": "subscribe",
            "subscriptions": [{"id": s, "channelId": c["id"]} for s, (c, _) in subscriptions.items()],
        }))
        received = {}
        clock_ns = None
        while not wanted <= set(received):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            try:
                message = ws.recv(timeout=remaining)
            except TimeoutError:
                break
            if not isinstance(message, bytes) or not message:
                continue
            if message[0] == TIME:
                (clock_ns,) = struct.unpack_from("<Q", message, 1)
                continue
            if message[0] != MESSAGE_DATA:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", message, 1)
            channel, decode = subscriptions[sub_id]
            fields, failure = decode(message[13:])
            topic = channel["topic"]
            if failure:
                failures.append(f"channel {topic}: {failure}")
            elif topic not in received:
                received[topic] = (log_time, fields, channel["schemaName"])
        for topic in sorted(wanted - set(received)):
            failures.append(f"channel {topic}: no message within {timeout_s} s")
        for topic, (log_time, fields, schema) in sorted(received.items()):
            lines.append(f"{topic:<14} {schema:<26} first at {log_time * 1e-9:8.3f} s, "
                         f"{len(fields)} fields")
        if clock_ns is None:
            failures.append("no time message (the server should broadcast the run's clock)")
        else:
            lines.append(f"server clock {clock_ns * 1e-9:.3f} s")
    return failures, lines


def check_legacy_refused(url):
    """A client offering only the legacy subprotocol is refused with HTTP 400 (documented)."""
    try:
        with connect(url, subprotocols=[LEGACY_SUBPROTOCOL], open_timeout=5):
            return [f"a {LEGACY_SUBPROTOCOL} client was accepted; docs/foxglove.md says it is not"]
    except Exception as error:  # noqa: BLE001 - the refusal is what is expected
        status = getattr(getattr(error, "response", None), "status_code", None)
        if status != 400:
            return [f"a {LEGACY_SUBPROTOCOL} client: expected HTTP 400, got {error!r}"]
    return []


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True, help="live-view port on 127.0.0.1")
    parser.add_argument("--expect-channel", action="append", default=[], metavar="NAME",
                        help="topic that must deliver a message (repeatable; default: all)")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds (default 60)")
    args = parser.parse_args()
    return report(
        "check_live",
        f"port {args.port}",
        lambda: check(args.port, args.expect_channel, args.timeout),
        lambda e: f"{type(e).__name__}: {e}",
    )


if __name__ == "__main__":
    sys.exit(main())
