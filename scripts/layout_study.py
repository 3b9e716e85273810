#!/usr/bin/env python3
"""The defect regime's layout study (docs/numerics.md, "The layouts
measured"): runs data/studies/held_x095.toml on each layout and prints the
error of u_max and of the force on the object at t = 40 and 50 against the
reference layout. u_max is the maximum of the element polynomial (each
element sampled on 21 x 21 points), not the nodal maximum.

    python3 scripts/layout_study.py [--activenem PATH] [--out DIR] [NAME ...]

With no NAME every layout but `k5_64x12` runs (the reference first: k = 4
on 64 x 12, ~3 min here; the others 10 to 50 s each); `k5_64x12`, the
reference's own check, is run only when named. Needs mcap, mcap-protobuf-support
and numpy (pip install mcap mcap-protobuf-support numpy).
"""
import argparse
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
from numpy.polynomial import legendre
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "data/studies/held_x095.toml"
D = "discretisation"
# name: (k, n_theta, n_r, grading, ray clustering, contact clustering)
LAYOUTS = {
    "reference": (4, 64, 12, 1.0, 0.5, 0.0),
    # the reference's own check: k = 5 on the same mesh (~15 min here)
    "k5_64x12": (5, 64, 12, 1.0, 0.5, 0.0),
    "24x4": (3, 24, 4, 2.0, 0.0, 0.0),
    "48x4": (3, 48, 4, 2.0, 0.0, 0.0),
    "24x8": (3, 24, 8, 1.0, 0.0, 0.0),
    "24x6c": (3, 24, 6, 1.0, 0.6, 0.0),
    "24x7c": (3, 24, 7, 1.0, 0.6, 0.0),
    "22x8c": (3, 22, 8, 1.0, 0.6, 0.0),
    "24x8c": (3, 24, 8, 1.0, 0.6, 0.0),
    "24x8cc": (3, 24, 8, 1.0, 0.6, 0.3),
    "k4_24x4c": (4, 24, 4, 1.0, 0.6, 0.0),
    "48x8": (3, 48, 8, 1.0, 0.0, 0.0),
}
TIMES = (40.0, 50.0)


def gll(k):
    c = np.zeros(k + 1)
    c[k] = 1
    return np.concatenate([[-1.0], np.sort(legendre.legroots(legendre.legder(c))), [1.0]])


def observe(run: Path):
    """u_max (element polynomial) and |F| at TIMES, and the last time."""
    topo, frames, force, last = None, {}, {}, 0.0
    with open(run / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, ch, _, msg in reader.iter_decoded_messages(topics=["/mesh/topology", "/frame", "/object"]):
            if ch.topic == "/mesh/topology":
                topo = msg
                continue
            last = max(last, msg.t)
            if not any(abs(msg.t - t) < 1e-9 for t in TIMES):
                continue
            if ch.topic == "/frame":
                frames[round(msg.t, 6)] = msg
            else:
                fx = msg.force_pressure_x + msg.force_viscous_x + msg.force_active_x
                fy = msg.force_pressure_y + msg.force_viscous_y + msg.force_active_y
                force[round(msg.t, 6)] = math.hypot(fx, fy)
    k = topo.order
    el = np.array(topo.elements).reshape(-1, (k + 1) ** 2)
    x, s = gll(k), np.linspace(-1, 1, 21)
    v = np.ones((len(s), k + 1))
    for i in range(k + 1):
        for j in range(k + 1):
            if j != i:
                v[:, i] *= (s - x[j]) / (x[i] - x[j])
    umax = {}
    for t, msg in frames.items():
        ux = np.array(msg.u_x)[el].reshape(-1, k + 1, k + 1)
        uy = np.array(msg.u_y)[el].reshape(-1, k + 1, k + 1)
        px = np.einsum("pj,qi,eji->epq", v, v, ux)
        py = np.einsum("pj,qi,eji->epq", v, v, uy)
        umax[t] = float(np.sqrt(px**2 + py**2).max())
    return umax, force, last


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--activenem", default=str(ROOT / "target/release/activenem"))
    ap.add_argument("--out", default="out/layout_study")
    ap.add_argument("names", nargs="*", help=f"layouts (default all): {', '.join(LAYOUTS)}")
    a = ap.parse_args()
    names = a.names or [n for n in LAYOUTS if n != "k5_64x12"]
    if "reference" not in names:
        names = ["reference"] + names
    results = {}
    for name in names:
        k, nt, nr, g, c, cc = LAYOUTS[name]
        run = Path(a.out) / name
        sets = [f"{D}.k={k}", f"{D}.n_theta={nt}", f"{D}.n_r={nr}", f"{D}.grading={g}",
                f"{D}.ray_clustering={c}", f"{D}.contact_clustering={cc}"]
        cmd = [a.activenem, "sim", str(SCENE), "-o", str(run), "--force"]
        for x in sets:
            cmd += ["--set", x]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode not in (0, 1):
            sys.exit(f"{name}: {done.stderr}")
        results[name] = observe(run)
    ref_u, ref_f, _ = results["reference"]
    print("layout       u_max t=40  u_max t=50  F t=40   F t=50   ran to t")
    for name in names:
        u, f, last = results[name]
        cells = []
        for t in TIMES:
            cells.append(f"{u[t] / ref_u[t] - 1:+.2%}" if t in u else "-")
        for t in TIMES:
            cells.append(f"{f[t] / ref_f[t] - 1:+.2%}" if t in f else "-")
        print(f"{name:12s} " + "  ".join(f"{c:>9s}" for c in cells) + f"  {last:g}")


if __name__ == "__main__":
    main()
