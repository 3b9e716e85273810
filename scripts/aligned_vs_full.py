#!/usr/bin/env python3
"""r_eq of the full model against zeta beside the sharply aligned model's.

The full model's curve is a quasi-static ramp of the fixed point (zeta from
0.7 to 8 over t = 0 to 4000 at alpha = 5: the `zeta_to_8` case of
`activenem validate --full`, or `activenem run` of data/scenarios/
circle_fixed_point.toml with physics.ramp.zeta); r_o(t) is read from its
object table and zeta(t) from the ramp in its scenario.toml. The aligned
model's r_eq is `activenem aligned --json` (it does not depend on alpha: the
flow is linear in it). Extra fixed points may be given as ZETA:R_EQ:LABEL.

  python3 scripts/aligned_vs_full.py RAMP_RUN_DIR ALIGNED_R_EQ OUT_STEM [ZETA:R_EQ:LABEL ...]
"""
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import pyarrow.parquet as pq

import figsave


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    run, aligned, stem = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    sc = tomllib.load(open(f"{run}/scenario.toml", "rb"))
    z0 = sc["physics"]["zeta"]
    ramp = sc["physics"]["ramp"]["zeta"]
    t0, t1, z1 = ramp["t_start"], ramp["t_end"], ramp["to"]
    obj = pq.read_table(f"{run}/object.parquet").to_pydict()
    zs, rs = [], []
    for t, r in zip(obj["t"], obj["r"]):
        if t0 <= t <= t1:
            zs.append(z0 + (z1 - z0) * (t - t0) / (t1 - t0))
            rs.append(r)
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(zs, rs, color="tab:blue", lw=2,
            label=f"full model, zeta ramped {z0:g} to {z1:g} over t = {t0:g} to {t1:g} (alpha = {sc['physics']['alpha']:g})")
    ax.axhline(aligned, color="tab:red", ls="--", lw=1.5,
               label=f"sharply aligned model: r_eq = {aligned:.4f} (any alpha)")
    for spec in sys.argv[4:]:
        z, r, label = spec.split(":", 2)
        ax.plot([float(z)], [float(r)], "o", ms=7, label=label)
    ax.set_xscale("log")
    ticks = [t for t in (0.5, 0.7, 1, 1.5, 2, 3, 4, 6, 8, 12) if min(zs) * 0.95 <= t <= max(zs) * 1.05]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("zeta (alignment rate, model units)")
    ax.set_ylabel("r_eq = |x_o| at the fixed point (object radii)")
    ax.set_title("The fixed point's r_eq: full model against the sharply aligned model")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    figsave.save(fig, stem, dpi=110)
    print(f"{stem}.png, {stem}.svg: {len(zs)} ramp frames, r from {min(rs):.5f} to {max(rs):.5f}")


if __name__ == "__main__":
    main()
