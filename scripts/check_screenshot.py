#!/usr/bin/env python3
"""Checks that a screenshot of the Rerun viewer shows a recording's data.

Usage: check_screenshot.py SHOT.png WIDTHxHEIGHT

The viewer's own interface is grey, so colour in the picture comes from the
recording: the fluid coloured by lam1 and by the director angle, the object,
the plotted time series. A blank or failed render (a uniform window, or the
interface with empty views) fails one of these:
  - the picture has the requested size (or a whole multiple of it: the
    viewer renders at its scale factor, 2 under Xvfb here);
  - no single colour covers more than 95 % of it (a blank window);
  - at least 4,000 distinct colours (antialiased field pictures and plots);
  - at least 2 % of its pixels are saturated (the largest and smallest of
    R, G, B differ by more than 60), that is, show data.
Prints the measured numbers either way; exits 1 on failure. Measured here
(rerun 0.36.3, Xvfb, llvmpipe): the main job's replay 3.5 % saturated with
15,743 colours, a chaotic run's 4.1 %, a recording with one text line 0.7 %
with 1,470 colours (fails). The commonest colour is the viewer's dark
background, and how much of the window it covers depends on the frame the
viewer shows when it takes the shot (29 % at the run's end, 82 % in a CI
run whose picture is not kept, 75 % for the one-line recording): it only
catches a blank window, while the saturated share and the colour count
tell data from an empty interface (10,793 colours and 5.6 % saturated in
that CI run).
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
    if top > 0.95 * n:
        failures.append(f"one colour covers {top / n:.1%} (> 95 %)")
    if len(colours) < 4000:
        failures.append(f"only {len(colours)} colours (< 4,000)")
    if saturated < 0.02 * n:
        failures.append(f"only {saturated / n:.2%} saturated pixels (< 2 %): no data shown")
    for f in failures:
        print(f"screenshot check failed: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
