#!/usr/bin/env python3
"""Runs in other containers: each run's trajectory inside its container
(top row, coloured by time, the object's outline at the end in grey) and
the object's folded polar angle atan2(|y|, |x|) with m_o against time
(bottom row: 45 degrees is a square's corner, 90 an ellipse's point of
minimum curvature).

Each RUN_DIR is a run folder with `scenario.toml` and `object.parquet`
(for instance the cases of `activenem validate --full` under
DIR/runs/<case>, or a folder `activenem track` wrote beside a copy of the
run's scenario).

  python3 scripts/container_runs.py OUT_STEM RUN_DIR[:LABEL] ...
"""
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
import pyarrow.parquet as pq

import figsave


def outline(geometry):
    """The container's wall as (x, y) arrays."""
    th = np.linspace(0.0, 2.0 * np.pi, 721)
    shape = geometry["container"]
    if shape == "circle":
        r = geometry["radius"]
        return r * np.cos(th), r * np.sin(th)
    if shape == "ellipse":
        a, b = geometry["semi_axes"]
        return a * np.cos(th), b * np.sin(th)
    if shape == "rounded_square":
        h, c = geometry["half_side"], geometry["corner_radius"]
        # the square shrunk by c, grown back by c: quarter circles at the
        # corners joined by the straight faces
        xs, ys = [], []
        for k, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
            phi = np.linspace(k * np.pi / 2, (k + 1) * np.pi / 2, 46)
            xs.append(sx * (h - c) + c * np.cos(phi))
            ys.append(sy * (h - c) + c * np.sin(phi))
        x, y = np.concatenate(xs), np.concatenate(ys)
        return np.append(x, x[0]), np.append(y, y[0])
    sys.exit(f"unknown container {shape!r}")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    stem, specs = sys.argv[1], sys.argv[2:]
    n = len(specs)
    fig, axes = plt.subplots(
        2, n, figsize=(5 * n, 9), gridspec_kw={"height_ratios": [3, 2]}, squeeze=False
    )
    for i, spec in enumerate(specs):
        run, _, label = spec.partition(":")
        try:
            with open(f"{run}/scenario.toml", "rb") as f:
                scene = tomllib.load(f)
            cols = pq.read_table(f"{run}/object.parquet").to_pydict()
        except OSError as e:
            sys.exit(f"RUN_DIR = {run}: needs scenario.toml and object.parquet ({e})")
        geo = scene["geometry"]
        t, x, y, m_o = (np.array(cols[k]) for k in ("t", "x", "y", "m_o"))
        top, bottom = axes[0][i], axes[1][i]
        wx, wy = outline(geo)
        top.plot(wx, wy, color="black", lw=1.2)
        points = np.column_stack([x, y])
        seg = LineCollection(
            np.stack([points[:-1], points[1:]], axis=1), cmap="viridis", linewidths=1.5
        )
        seg.set_array(t[:-1])
        top.add_collection(seg)
        a = geo["object_radius"]
        th = np.linspace(0.0, 2.0 * np.pi, 181)
        top.plot(x[-1] + a * np.cos(th), y[-1] + a * np.sin(th), color="0.6", lw=1)
        top.plot([x[0]], [y[0]], "o", color="C3", ms=5, label="start")
        top.set_aspect("equal")
        top.set_xlabel("x_o")
        top.set_ylabel("y_o")
        top.legend(loc="lower left", fontsize=8)
        p = scene["physics"]
        title = label or scene.get("name", run)
        top.set_title(
            f"{title}\nalpha = {p['alpha']}, zeta = {p['zeta']}, t = 0 to {t[-1]:.0f}", fontsize=10
        )
        fig.colorbar(seg, ax=top, label="t", shrink=0.7, pad=0.02, fraction=0.04)
        angle = np.degrees(np.arctan2(np.abs(y), np.abs(x)))
        bottom.plot(t, angle, color="C0", lw=1.2, label="atan2(|y_o|, |x_o|)")
        bottom.set_ylim(-3, 93)
        bottom.set_yticks([0, 15, 30, 45, 60, 75, 90])
        bottom.set_xlabel("t")
        bottom.set_ylabel("folded polar angle (degrees)", color="C0")
        bottom.grid(alpha=0.3)
        right = bottom.twinx()
        right.plot(t, m_o, color="C1", lw=1, alpha=0.8, label="m_o")
        right.set_ylim(-0.7, 1.2)
        right.set_ylabel("m_o", color="C1")
        lines = bottom.get_lines() + right.get_lines()
        bottom.legend(lines, [l.get_label() for l in lines], loc="lower right", fontsize=8)
    fig.tight_layout()
    figsave.save(fig, stem)


if __name__ == "__main__":
    main()
