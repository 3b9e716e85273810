#!/usr/bin/env python3
"""Checks that a screenshot of the Rerun viewer shows a recording's data.

Usage: check_screenshot.py SHOT.png WIDTHxHEIGHT

The viewer's own interface is grey, so colour in the picture comes from the
recording: the fluid coloured by lam1 and by the director angle, the object,
the plotted time series. A blank or failed render (a uniform window, or the
interface with empty views) fails one of these:
  - the picture has the requested size (or a whole multiple of it: the
    viewer renders at its scale factor, 2 under Xvfb here);
  - no single colour covers more than 80 % of it;
  - at least 200 distinct colours;
  - at least 2 % of its pixels are saturated (the largest and smallest of
    R, G, B differ by more than 60), that is, show data.
Prints the measured numbers either way; exits 1 on failure. Measured here
(rerun 0.36.3, Xvfb, llvmpipe): the main job's replay 3.4 % saturated, a
chaotic run's 4.1 %, a recording with one text line 0.7 % (fails).
"""
import sys

from PIL import Image


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2])
        return 2
    path, size = sys.argv[1], sys.argv[2]
    want = tuple(int(v) for v in size.split("x"))
    im = Image.open(path).convert("RGB")
    w, h = im.size
    n = w * h
    colours = im.getcolors(n)
    top = max(c for c, _ in colours)
    saturated = sum(c for c, rgb in colours if max(rgb) - min(rgb) > 60)
    print(
        f"{path}: {w}x{h}, {len(colours)} colours, the commonest covers "
        f"{top / n:.1%}, saturated pixels {saturated / n:.1%}"
    )
    failures = []
    scale = w // want[0]
    if scale < 1 or (w, h) != (scale * want[0], scale * want[1]):
        failures.append(f"size {w}x{h}, not a whole multiple of the requested {size}")
    if top > 0.8 * n:
        failures.append(f"one colour covers {top / n:.1%} (> 80 %)")
    if len(colours) < 200:
        failures.append(f"only {len(colours)} colours (< 200)")
    if saturated < 0.02 * n:
        failures.append(f"only {saturated / n:.2%} saturated pixels (< 2 %): no data shown")
    for f in failures:
        print(f"screenshot check failed: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
