#!/usr/bin/env python3
"""What a tracked run did, from its folder (run.mcap and the tables of
`activenem track`): events by kind, the values m_o took, frames where the
charge identity m_wall = m_o + (n_plus - n_minus) / 2 fails, the range of
r_o and the closest approach to the wall, m_o and r_o over the last
`--window` time units, and the projections onto the physical set
(docs/numerics.md, "The defect regime").

    python3 scripts/run_summary.py RUN_DIR [--window 1000]

Needs pyarrow, mcap and mcap-protobuf-support.
"""
import argparse
import collections
import math
from pathlib import Path

import pyarrow.parquet as pq
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--window", type=float, default=1000.0)
    a = ap.parse_args()
    ob = pq.read_table(a.run / "object.parquet").to_pydict()
    ev = pq.read_table(a.run / "events.parquet").to_pydict()
    n = len(ob["t"])
    t_end = ob["t"][-1]
    r = [math.hypot(x, y) for x, y in zip(ob["x"], ob["y"])]
    bad = [
        ob["t"][i]
        for i in range(n)
        if abs(ob["m_wall"][i] - ob["m_o"][i] - 0.5 * (ob["n_plus"][i] - ob["n_minus"][i])) > 1e-9
    ]
    print(f"{a.run}: {n} frames to t = {t_end:g}")
    kinds = collections.Counter(ev["kind"])
    print(f"events: {len(ev['kind'])}: " + ", ".join(f"{k} {v}" for k, v in kinds.most_common()))
    print(f"unbalanced rows: {sum(1 for b in ev['balanced'] if not b)}")
    print("m_o values (frames): " + ", ".join(f"{k:g}: {v}" for k, v in sorted(collections.Counter(ob['m_o']).items())))
    print(f"charge identity fails on {len(bad)} of {n} frames" + (f" (first at t = {bad[0]:g})" if bad else ""))
    print(f"r_o from {min(r):.4f} to {max(r):.4f}, last {r[-1]:.4f}")
    bulk = [ob["t"][i] for i in range(n) if ob["n_plus"][i] + ob["n_minus"][i] > 0]
    print(f"last frame with a bulk defect: t = {bulk[-1]:g}" if bulk else "no bulk defect")
    w = [i for i in range(n) if ob["t"][i] >= t_end - a.window]
    mo = collections.Counter(ob["m_o"][i] for i in w)
    print(
        f"last {a.window:g}: r_o from {min(r[i] for i in w):.4f} to {max(r[i] for i in w):.4f}, m_o "
        + ", ".join(f"{k:g}: {v}" for k, v in sorted(mo.items()))
    )
    diags = []
    with open(a.run / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=["/diagnostics"]):
            diags.append(msg)
    closest = min(diags, key=lambda d: d.gap)
    nodes = sum(d.projected_nodes for d in diags)
    frames = sum(1 for d in diags if d.projected_nodes)
    deepest = min((d.lam1_min_projected for d in diags if d.projected_nodes), default=0.0)
    points = sum(d.projected_points for d in diags)
    print(f"closest approach to the wall: {closest.gap:.3e} at t = {closest.t:g}")
    print(f"projected node values: {nodes} in {frames} frames (deepest lam1 {deepest:.2e}); projected point evaluations: {points}")


if __name__ == "__main__":
    main()
