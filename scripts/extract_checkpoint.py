#!/usr/bin/env python3
"""Copy a recording's run config, mesh topology, last frame and last
checkpoint into a small MCAP file that `activenem sim --resume` (and
`Recording::open`) read like the original: a state to start from, without
the run's history.

    python3 scripts/extract_checkpoint.py RUN.mcap OUT.mcap

Needs mcap (pip install mcap). The regression checkpoints in
data/regression/ were made this way (their README says from which runs).
"""
import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def main(src: str, dst: str) -> None:
    keep_all = {"/run/config", "/mesh/topology"}
    last = {}
    first = []
    with open(src, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        header = reader.get_header()
        for schema, channel, message in reader.iter_messages():
            if channel.topic in keep_all:
                first.append((schema, channel, message))
            elif channel.topic in ("/frame", "/checkpoint"):
                last[channel.topic] = (schema, channel, message)
        metadata = list(reader.iter_metadata())
    if "/checkpoint" not in last:
        sys.exit(f"{src}: no checkpoint")
    messages = [(s, c, m, m.data) for s, c, m in first + [last["/frame"], last["/checkpoint"]]]
    write(dst, header, messages, metadata)


def write(dst: str, header, messages, metadata) -> None:
    """Writes `messages` ((schema, channel, message, data) in order) and
    `metadata` to a zstd MCAP file at `dst` with `header`'s profile."""
    with open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile=header.profile, library=header.library)
        schema_ids, channel_ids = {}, {}
        for schema, channel, message, data in messages:
            if schema.id not in schema_ids:
                schema_ids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channel_ids:
                channel_ids[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schema_ids[schema.id], channel.metadata
                )
            w.add_message(
                channel_ids[channel.id],
                log_time=message.log_time,
                data=data,
                publish_time=message.publish_time,
                sequence=message.sequence,
            )
        for m in metadata:
            w.add_metadata(m.name, m.metadata)
        w.finish()

if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
