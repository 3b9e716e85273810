#!/usr/bin/env python3
"""The wall-ward force on held objects against time, and its rate of change.

Each RUN_DIR is a run of an object held fixed (`object.fixed = true`, for
instance the `held_*` cases of `activenem validate`, under
DIR/runs/<case>); its object table gives the force (f_x, f_y), projected on
the outward radius through the object's centre, and m_o. The left panel is
the force, the right one |d f_r / dt| on a log axis: a steady force decays
exponentially there (a straight line), an unsteady one turns up; a cross
marks where m_o first leaves +1 (the radial state lost).

  python3 scripts/held_force.py OUT_STEM RUN_DIR[:LABEL] ...
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq

import figsave


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    stem = sys.argv[1]
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 5))
    for i, spec in enumerate(sys.argv[2:]):
        run, _, label = spec.partition(":")
        cols = pq.read_table(f"{run}/object.parquet").to_pydict()
        t, x, y, r = (np.array(cols[k]) for k in ("t", "x", "y", "r"))
        fr = (np.array(cols["f_x"]) * x + np.array(cols["f_y"]) * y) / r
        m_o = np.array(cols["m_o"])
        label = label or f"r_o = {r[0]:.3f}"
        c = f"C{i}"
        left.plot(t, fr, color=c, lw=1.5, label=label)
        rate = np.abs(np.diff(fr)) / np.diff(t)
        right.plot(t[1:], rate, color=c, lw=1.2, label=label)
        lost = np.nonzero(m_o != 1.0)[0]
        if len(lost):
            k = lost[0]
            left.plot([t[k]], [fr[k]], "x", color=c, ms=9, mew=2)
            right.plot([t[k]], [rate[max(k - 1, 0)]], "x", color=c, ms=9, mew=2)
            print(f"{run}: m_o leaves +1 at t = {t[k]:g}")
        w = t >= t[-1] - 500
        print(f"{run}: f_r(end) = {fr[-1]:+.5f}, range over the last 500 = {np.ptp(fr[w]):.3e}")
    left.set_ylim(-2, 4.5)
    left.set_xlabel("t (model time units)")
    left.set_ylabel("wall-ward force f_r (model units; < 0: away from the wall)")
    left.set_title("Held objects: the force (x: m_o leaves +1)")
    right.set_yscale("log")
    right.set_xlabel("t (model time units)")
    right.set_ylabel("|d f_r / dt| (per time unit)")
    right.set_title("Its rate of change: steady decays, unsteady turns up")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    figsave.save(fig, stem, dpi=100)
    print(f"{stem}.png, {stem}.svg")


if __name__ == "__main__":
    main()
