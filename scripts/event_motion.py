#!/usr/bin/env python3
"""How far defects move per output interval in a tracked run, and how many
events need more motion than that: the numbers behind the events table's
`travel` column in docs/open-questions.md.

    python3 scripts/event_motion.py RUN_DIR [RUN_DIR ...]

For each folder (the tables of `activenem track`): the median, 99th
percentile and largest displacement of a tracked defect between
consecutive frames (defects.parquet), the events by kind, those not
balanced, and the boundary events (object or wall) whose travel exceeds
that 99th percentile. Needs pyarrow.
"""
import collections
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq


def main(dirs: list[str]) -> None:
    for d in map(Path, dirs):
        defects = pq.read_table(d / "defects.parquet").to_pylist()
        events = pq.read_table(d / "events.parquet").to_pylist()
        by_track = collections.defaultdict(list)
        for r in defects:
            by_track[r["track_id"]].append(r)
        steps = []
        for rows in by_track.values():
            rows.sort(key=lambda r: r["frame"])
            for a, b in zip(rows, rows[1:]):
                if b["frame"] == a["frame"] + 1:
                    steps.append(math.hypot(b["x"] - a["x"], b["y"] - a["y"]))
        steps.sort()
        q = lambda f: steps[min(len(steps) - 1, int(f * len(steps)))] if steps else float("nan")
        p99 = q(0.99)
        far = [
            e for e in events
            if e["place"] in ("object", "wall") and e.get("travel") is not None and e["travel"] > p99
        ]
        kinds = collections.Counter(e["kind"] for e in events)
        print(f"{d}: {len(steps)} steps, median {q(0.5):.3f}, 99th percentile {p99:.3f}, largest {q(1.0):.3f}")
        print(f"  {len(events)} events {dict(kinds)}; not balanced {sum(not e['balanced'] for e in events)}")
        print(f"  boundary events with travel > {p99:.3f}: {len(far)}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
