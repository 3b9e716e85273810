#!/usr/bin/env python3
"""Compare two run folders bit for bit: every column of object.parquet,
defects.parquet, tracks.parquet and events.parquet, and every message on the
MCAP topics /frame and /object (payload bytes, in order). Table metadata
(the run config, the source hash) is reported but not compared, so a run of
a build whose resolved scenario gained keys still compares.

    python3 scripts/compare_runs.py RUN_A RUN_B [--frames N]

--frames N compares only the first N messages of each topic (a longer run
against a shorter one). --prefix accepts a message of RUN_B that starts with
RUN_A's bytes and goes on (RUN_B's build records fields RUN_A's did not:
protobuf writes fields in the order of their numbers, so new fields come
last). Exits 0 when identical, 1 otherwise. Needs pyarrow
and mcap (pip install pyarrow mcap).
"""
import argparse
import sys
from pathlib import Path

import pyarrow.parquet as pq
from mcap.reader import make_reader


def tables(a: Path, b: Path, rows: int | None) -> bool:
    same = True
    for name in ["object", "defects", "tracks", "events"]:
        ta, tb = pq.read_table(a / f"{name}.parquet"), pq.read_table(b / f"{name}.parquet")
        if rows is not None and name == "object":
            ta, tb = ta.slice(0, rows), tb.slice(0, rows)
        if ta.column_names != tb.column_names:
            print(f"{name}: columns differ: {ta.column_names} vs {tb.column_names}")
            same = False
            continue
        if rows is None and ta.num_rows != tb.num_rows:
            print(f"{name}: {ta.num_rows} rows vs {tb.num_rows}")
            same = False
            continue
        diff = [c for c in ta.column_names if not ta.column(c).equals(tb.column(c))]
        if diff:
            print(f"{name}: columns differ in values: {diff}")
            same = False
        else:
            print(f"{name}: {ta.num_rows} rows identical")
    return same


def messages(path: Path, topic: str, limit: int | None):
    with open(path, "rb") as f:
        for i, (_, _, m) in enumerate(make_reader(f).iter_messages(topics=[topic])):
            if limit is not None and i >= limit:
                return
            yield m.log_time, m.data


def recordings(a: Path, b: Path, limit: int | None, prefix: bool) -> bool:
    same = True
    for topic in ["/frame", "/object"]:
        ma = list(messages(a / "run.mcap", topic, limit))
        mb = list(messages(b / "run.mcap", topic, limit))
        if len(ma) != len(mb):
            print(f"{topic}: {len(ma)} messages vs {len(mb)}")
            same = False
        def same_message(x, y):
            if prefix:
                return x[0] == y[0] and y[1][: len(x[1])] == x[1]
            return x == y

        bad = [i for i, (x, y) in enumerate(zip(ma, mb)) if not same_message(x, y)]
        if bad:
            print(f"{topic}: {len(bad)} messages differ, the first at index {bad[0]}")
            same = False
        else:
            what = "identical up to RUN_A's length" if prefix else "identical"
            print(f"{topic}: {min(len(ma), len(mb))} messages {what}")
    return same


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--frames", type=int, default=None, help="compare only the first N frames and rows")
    ap.add_argument("--prefix", action="store_true", help="RUN_B's messages may go on past RUN_A's (fields added since)")
    args = ap.parse_args()
    ok = tables(args.a, args.b, args.frames)
    ok = recordings(args.a, args.b, args.frames, args.prefix) and ok
    print("identical" if ok else "DIFFERENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
