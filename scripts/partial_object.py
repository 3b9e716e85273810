#!/usr/bin/env python3
"""The object's path in a recording, also one still being written
(`run.mcap.partial`, which has no summary yet): every EVERY time units
(default 1000) the time, the centre (x_o, y_o), its polar angle folded by
the two mirrors (atan2(|y|, |x|), degrees), the object's speed and its gap
to the container wall (the wall sampled at 20,000 points, from the run's
own scenario in the recording's metadata). Reads up to the last complete
record, so a live run can be followed without stopping it.

    python3 scripts/partial_object.py RUN.mcap[.partial] [EVERY]

Needs mcap and mcap-protobuf-support (pip install mcap mcap-protobuf-support).
"""
import sys
import tomllib

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from container_runs import outline
from script_args import path_and_span


def main():
    path, every = path_and_span(__doc__, "EVERY", 1000.0)
    schemas, channels, scene, rows = {}, {}, None, []
    decode = DecoderFactory()
    next_t = 0.0
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Metadata) and "scenario_toml" in rec.metadata:
                    scene = tomllib.loads(rec.metadata["scenario_toml"])
                elif isinstance(rec, Message):
                    c = channels[rec.channel_id]
                    t = rec.log_time / 1e9
                    if c.topic == "/object" and t >= next_t:
                        m = decode.decoder_for(c.message_encoding, schemas[c.schema_id])(rec.data)
                        rows.append((t, m.x_o, m.y_o, np.hypot(m.u_x, m.u_y)))
                        next_t = t + every
        except (McapError, EOFError, ValueError) as e:
            # a recording still being written ends in the middle of a record
            print(f"(read to the last complete record: {type(e).__name__})")
    if not rows:
        sys.exit(f"{path}: no /object messages")
    wall = None
    if scene is not None:
        wx, wy = outline(scene["geometry"])
        wall = np.column_stack([np.interp(np.linspace(0, len(wx) - 1, 20000), np.arange(len(wx)), wx),
                                np.interp(np.linspace(0, len(wy) - 1, 20000), np.arange(len(wy)), wy)])
        a = scene["geometry"]["object_radius"]
    print(f"{'t':>9} {'x_o':>11} {'y_o':>11} {'angle':>6} {'speed':>10} {'gap':>9}")
    for t, x, y, u in rows:
        ang = np.degrees(np.arctan2(abs(y), abs(x)))
        gap = np.hypot(wall[:, 0] - x, wall[:, 1] - y).min() - a if wall is not None else np.nan
        print(f"{t:9.1f} {x:+11.6f} {y:+11.6f} {ang:6.1f} {u:10.3e} {gap:9.4f}")


if __name__ == "__main__":
    main()
