"""Aggregate statistics of a batch of trials."""

from __future__ import annotations

import math

import numpy as np


def wilson_interval(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95% Wilson score interval of a success rate (the normal interval misbehaves near 0 and 1)."""
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def summarize(results: list[dict]) -> dict:
    """Success rate with its interval, and time / force statistics over the successful trials."""
    n = len(results)
    ok = [r for r in results if r["success"]]
    lo, hi = wilson_interval(len(ok), n)
    times = np.array([r["time_s"] for r in ok]) if ok else np.array([np.nan])
    peaks = np.array([r["peak_force_n"] for r in results]) if results else np.array([np.nan])
    return {
        "trials": n,
        "successes": len(ok),
        "success_rate": len(ok) / n if n else 0.0,
        "success_ci95": [lo, hi],
        "time_mean_s": float(np.nanmean(times)),
        "time_median_s": float(np.nanmedian(times)),
        "peak_force_mean_n": float(np.nanmean(peaks)),
        "peak_force_max_n": float(np.nanmax(peaks)),
        "errors": sum(1 for r in results if r.get("error")),
    }
