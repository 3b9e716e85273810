#!/usr/bin/env python3
"""A ramped run window by window: for each window of WINDOW time units
(default 250) the ramped parameters at its middle (linear between the
ramp's t_start and t_end, as the solver ramps them), the object's smallest
and largest r_o, whether it passes the centre (smallest r_o below 0.1 of
the largest, the analysis' centre_tol), the defect events and the values
m_o takes. Shorter than the analysis' windows need to be (three cycles),
it shows where along a ramp a limit cycle ends: the first window that
stops passing the centre or gains events.

RUN_DIR holds `scenario.toml`, `object.parquet` and `events.parquet` (a run
folder of `activenem run`, or DIR/runs/<case> of `activenem validate`).

    python3 scripts/ramp_windows.py RUN_DIR [WINDOW]
"""
import math
import sys
import tomllib

import pyarrow.parquet as pq

from script_args import path_and_span


def ramped(physics, key, t):
    """The parameter `key` at time t."""
    base = physics[key]
    ramp = physics.get("ramp", {}).get(key)
    if not ramp:
        return base
    t0, t1, to = ramp["t_start"], ramp["t_end"], ramp["to"]
    if t <= t0:
        return base
    if t >= t1:
        return to
    return base + (to - base) * (t - t0) / (t1 - t0)


def main():
    run, width = path_and_span(__doc__, "WINDOW", 250.0)
    try:
        with open(f"{run}/scenario.toml", "rb") as f:
            physics = tomllib.load(f)["physics"]
    except OSError as e:
        sys.exit(f"RUN_DIR = {run}: no scenario.toml to read ({e.strerror})")
    keys = [k for k in ("alpha", "zeta", "d_t") if k in physics.get("ramp", {})]
    o = pq.read_table(f"{run}/object.parquet", columns=["t", "r", "m_o"]).to_pydict()
    ev = pq.read_table(f"{run}/events.parquet", columns=["t"]).to_pydict()["t"]
    t_end = o["t"][-1]
    print("  window        " + "".join(f"{k:>9}" for k in keys)
          + "   min r_o   max r_o  centre  events  m_o")
    t0 = o["t"][0]
    for w in range(max(1, math.ceil((t_end - t0) / width - 1e-9))):
        a = t0 + w * width
        b = min(a + width, t_end)
        idx = [i for i, t in enumerate(o["t"]) if a <= t <= b]
        if not idx:
            sys.exit(f"WINDOW = {width:g}: the window [{a:g}, {b:g}] holds no frame; "
                     "take a window longer than the output interval")
        r = [o["r"][i] for i in idx]
        m = sorted({o["m_o"][i] for i in idx if o["m_o"][i] == o["m_o"][i]})
        n_ev = sum(1 for t in ev if a < t <= b)
        mid = 0.5 * (a + b)
        vals = "".join(f"{ramped(physics, k, mid):9.4g}" for k in keys)
        centre = "yes" if min(r) < 0.1 * max(r) else "no"
        print(f"{a:7.0f}-{b:<7.0f}{vals}  {min(r):8.4f}  {max(r):8.4f}  {centre:>6}  {n_ev:6d}  "
              + ",".join(f"{v:+g}" for v in m))


if __name__ == "__main__":
    main()
