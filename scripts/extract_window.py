#!/usr/bin/env python3
"""Copy a stretch of a recording into a small MCAP file that `activenem
track` (and `Recording::open`) read like the original: the run config, the
mesh topology, the frames with T0 <= t <= T1 holding only the node
positions and D (the velocity, pressure and tractions are dropped), and the
/object messages at those frames' times.

    python3 scripts/extract_window.py RUN.mcap OUT.mcap T0 T1

Needs mcap (pip install mcap). The regression stretch in data/regression/
was made this way (its README says from which run).
"""
import struct
import sys

from mcap.reader import make_reader

from extract_checkpoint import write

# Frame fields kept: t, step, x_o, y_o, x, y, d11, d12 (activenem.proto)
FRAME_KEEP = {1, 2, 3, 4, 5, 6, 7, 8}


def varint(b: bytes, i: int) -> tuple[int, int]:
    v, s = 0, 0
    while True:
        c = b[i]
        i += 1
        v |= (c & 0x7F) << s
        s += 7
        if c < 0x80:
            return v, i


def fields(b: bytes):
    """(field number, wire bytes) of each field of a protobuf message."""
    i = 0
    while i < len(b):
        start = i
        key, i = varint(b, i)
        num, wire = key >> 3, key & 7
        if wire == 0:
            _, i = varint(b, i)
        elif wire == 1:
            i += 8
        elif wire == 2:
            n, i = varint(b, i)
            i += n
        elif wire == 5:
            i += 4
        else:
            raise ValueError(f"wire type {wire}")
        yield num, b[start:i]


def time_of(b: bytes) -> float:
    """Field 1 (double t) of a Frame or ObjectState."""
    for num, raw in fields(b):
        if num == 1:
            return struct.unpack("<d", raw[-8:])[0]
    return 0.0


def main(src: str, dst: str, t0: float, t1: float) -> None:
    keep = []
    times = set()
    objects = []
    with open(src, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        for schema, channel, message in reader.iter_messages():
            if channel.topic in ("/run/config", "/mesh/topology"):
                keep.append((schema, channel, message, message.data))
            elif channel.topic == "/frame":
                t = time_of(message.data)
                if t0 <= t <= t1:
                    data = b"".join(raw for num, raw in fields(message.data) if num in FRAME_KEEP)
                    keep.append((schema, channel, message, data))
                    times.add(t)
            elif channel.topic == "/object":
                objects.append((schema, channel, message, message.data))
        metadata = list(reader.iter_metadata())
    keep += [o for o in objects if time_of(o[3]) in times]
    keep.sort(key=lambda m: m[2].log_time)
    write(dst, header, keep, metadata)
    print(f"{dst}: {len(times)} frames from t = {min(times)} to {max(times)}")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
