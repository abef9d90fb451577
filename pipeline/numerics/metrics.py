"""Error metrics of the work-precision study: relative errors, force curves F(u) on a common
displacement grid and their differences, the final force, the jamming area fraction and the
pairwise spread over replicate specimens. SI units (m, N).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd


def relative_error(value: float, exact: float) -> float:
    """|value - exact| / |exact| (NaN when either is not finite)."""
    if not (np.isfinite(value) and np.isfinite(exact)) or exact == 0:
        return math.nan
    return abs(value - exact) / abs(exact)


def force_curve(series: pd.DataFrame, grid: np.ndarray, side: str = "bottom") -> np.ndarray:
    """Wall force F(u) [N] of a run's series interpolated on the displacement ``grid`` [m]."""
    u = series[f"wall_{side}_displacement"].to_numpy(float)
    f = series[f"wall_{side}_force"].to_numpy(float)
    order = np.argsort(u, kind="stable")
    return np.interp(grid, u[order], f[order])


def curve_difference(curve: np.ndarray, reference: np.ndarray) -> float:
    """Relative L2 difference ||F - F_ref|| / ||F_ref|| of two curves on the same grid."""
    curve, reference = np.asarray(curve, float), np.asarray(reference, float)
    norm = math.sqrt(float(np.mean(reference**2)))
    if norm == 0 or not np.all(np.isfinite(curve)):
        return math.nan
    return math.sqrt(float(np.mean((curve - reference) ** 2))) / norm


def final_mean(curve: np.ndarray, fraction: float) -> float:
    """Mean of the last ``fraction`` of a curve on a uniform grid (the final force)."""
    curve = np.asarray(curve, float)
    k = max(1, int(round(fraction * curve.size)))
    return float(np.mean(curve[-k:]))


def jamming_area_fraction(series: pd.DataFrame, threshold: float, side: str = "bottom") -> float:
    """Area fraction at which the wall force first exceeds ``threshold`` [N], interpolated
    between records; NaN if it never does."""
    f = series[f"wall_{side}_force"].to_numpy(float)
    phi = series["area_fraction"].to_numpy(float)
    above = np.nonzero(f > threshold)[0]
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(phi[0])
    w = (threshold - f[k - 1]) / (f[k] - f[k - 1])
    return float(phi[k - 1] + w * (phi[k] - phi[k - 1]))


def pairwise_spread(values) -> float:
    """Mean pairwise relative difference of scalars: mean |a - b| / (|a| + |b|) * 2."""
    values = [float(v) for v in values if np.isfinite(v)]
    pairs = list(itertools.combinations(values, 2))
    if not pairs:
        return math.nan
    return float(np.mean([2 * abs(a - b) / (abs(a) + abs(b)) for a, b in pairs]))


def pairwise_curve_spread(curves) -> float:
    """Mean pairwise relative L2 difference of curves on one grid (normalised by the pair's
    mean norm): the seed spread matching ``curve_difference``."""
    out = []
    for a, b in itertools.combinations([np.asarray(c, float) for c in curves], 2):
        norm = 0.5 * (math.sqrt(float(np.mean(a**2))) + math.sqrt(float(np.mean(b**2))))
        if norm > 0:
            out.append(math.sqrt(float(np.mean((a - b) ** 2))) / norm)
    return float(np.mean(out)) if out else math.nan
