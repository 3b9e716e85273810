"""Saving a matplotlib figure as STEM.png and STEM.svg, each written
beside its target and renamed over it, so an old figure stays whole until
the new one is (the scripts' shared helper)."""
import os


def save(fig, stem, dpi=100):
    """Writes `fig` to `stem`.png and `stem`.svg atomically."""
    for ext in ("png", "svg"):
        tmp = f"{stem}.tmp.{ext}"
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, f"{stem}.{ext}")
