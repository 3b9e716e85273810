#!/usr/bin/env python3
"""The growth (positive) or decay (negative) rate of a run's flow over a
span of time: the least-squares slope of ln u_max (the largest fluid speed)
and of ln |U| (the object's speed) against t, per time unit, from the
run's `object.parquet`. A state near a steady one relaxes or departs at one
rate, which both slopes then share.

    python3 scripts/decay_rate.py RUN_DIR:T0:T1 ...
"""
import math
import sys

import pyarrow.parquet as pq


def slope(ts, ys):
    mt, my = sum(ts) / len(ts), sum(ys) / len(ys)
    return sum((a - mt) * (b - my) for a, b in zip(ts, ys)) / sum((a - mt) ** 2 for a in ts)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for spec in sys.argv[1:]:
        try:
            run, t0, t1 = spec.rsplit(":", 2)
            t0, t1 = float(t0), float(t1)
        except ValueError:
            sys.exit(f"{spec}: expected RUN_DIR:T0:T1 with T0 < T1 in model time")
        if not t0 < t1:
            sys.exit(f"{spec}: T0 = {t0} must be below T1 = {t1}")
        try:
            d = pq.read_table(f"{run}/object.parquet", columns=["t", "u_max", "u_x", "u_y"]).to_pydict()
        except OSError as e:
            sys.exit(f"RUN_DIR = {run}: no object.parquet to read ({e})")
        out = []
        for name, value in (("u_max", lambda i: d["u_max"][i]),
                            ("|U|", lambda i: math.hypot(d["u_x"][i], d["u_y"][i]))):
            pts = [(t, math.log(value(i))) for i, t in enumerate(d["t"])
                   if t0 <= t <= t1 and value(i) > 0]
            if len(pts) < 2:
                out.append(f"{name}: fewer than 2 frames in [{t0:g}, {t1:g}]")
                continue
            out.append(f"{name} {slope(*zip(*pts)):+.3e} per time unit ({len(pts)} frames)")
        print(f"{run} [{t0:g}, {t1:g}]: " + "; ".join(out))


if __name__ == "__main__":
    main()
