"""Mohr-Coulomb failure envelope from biaxial states (STUDY section 10).

2D, compression positive, stresses in N/m: p = (sigma1 + sigma3) / 2 is the centre of a test's
Mohr circle and q / 2 = (sigma1 - sigma3) / 2 its radius. The envelope tau = c + sigma tan(phi)
is tangent to every circle iff

    q / 2 = c cos(phi) + p sin(phi),

a straight line in (p, q/2) with slope b = sin(phi) and intercept a = c cos(phi). It is fitted
by ordinary least squares over all tests; nothing forces c = 0. Two intervals are given:

- ``ols``: the pooled fit's parameter intervals (Student t on the residual variance; c by the
  delta method from the covariance of a and b);
- ``seeds``: the line fitted for each seed (a replicate specimen) over the pressures, then the
  mean over seeds +- t(n-1) * std / sqrt(n) (needs two or more seeds and two pressures each).

``c_over_p`` is the cohesion over the mean p of the fitted states: how large c is against the
stresses it was fitted at.
"""

from __future__ import annotations

import numpy as np
from scipy import stats


def _line_fit(p: np.ndarray, half_q: np.ndarray) -> tuple[float, float, np.ndarray, int]:
    """(intercept a, slope b, covariance 2x2, degrees of freedom) of half_q = a + b p."""
    n = p.size
    design = np.column_stack([np.ones(n), p])
    coef, *_ = np.linalg.lstsq(design, half_q, rcond=None)
    dof = n - 2
    residual = half_q - design @ coef
    s2 = float(residual @ residual) / dof if dof > 0 else float("nan")
    cov = s2 * np.linalg.inv(design.T @ design)
    return float(coef[0]), float(coef[1]), cov, dof


def _phi_c(a: float, b: float) -> tuple[float, float]:
    """Friction angle (degrees) and cohesion (N/m) of the line q/2 = a + b p."""
    if not -1.0 < b < 1.0:
        return float("nan"), float("nan")
    return float(np.degrees(np.arcsin(b))), float(a / np.sqrt(1.0 - b * b))


def fit_envelope(
    p: np.ndarray,
    q: np.ndarray,
    seed: np.ndarray | None = None,
    confidence: float = 0.95,
) -> dict:
    """Mohr-Coulomb envelope through biaxial states.

    ``p``, ``q``: mean stress and deviator (N/m) of each test's state (peak or residual);
    ``seed``: the replicate each state belongs to (optional). Returns a dict with ``phi_deg``,
    ``c`` (N/m), ``c_over_p``, ``sin_phi``, ``n_states``, ``p_mean`` (N/m), the residual
    ``rms`` of q/2 (N/m) and, for each of ``ols`` and ``seeds``, the interval bounds
    ``<name>_lo_<method>`` / ``<name>_hi_<method>`` of phi_deg, c and c_over_p (NaN where the
    data cannot give one).
    """
    p = np.asarray(p, dtype=float)
    half_q = 0.5 * np.asarray(q, dtype=float)
    if p.shape != half_q.shape:
        raise ValueError(f"p and q differ in shape: {p.shape} against {half_q.shape}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: must lie in (0, 1)")
    ok = np.isfinite(p) & np.isfinite(half_q)
    if seed is not None:
        seed = np.asarray(seed)[ok]
    p, half_q = p[ok], half_q[ok]
    if p.size < 2 or np.ptp(p) == 0:
        raise ValueError(
            f"the envelope needs states at two or more mean stresses, got {p.size} state(s) at "
            f"p = {np.unique(p).tolist()} N/m"
        )
    a, b, cov, dof = _line_fit(p, half_q)
    phi, c = _phi_c(a, b)
    p_mean = float(np.mean(p))
    residual = half_q - (a + b * p)
    out = {
        "phi_deg": phi,
        "sin_phi": b,
        "c": c,
        "c_over_p": c / p_mean,
        "n_states": int(p.size),
        "p_mean": p_mean,
        "rms": float(np.sqrt(np.mean(residual**2))),
    }
    nan = float("nan")
    # pooled least squares: t on the residual variance; phi from the bounds of sin(phi)
    if dof > 0 and np.all(np.isfinite(cov)):
        t = float(stats.t.ppf(0.5 + 0.5 * confidence, dof))
        se_b = float(np.sqrt(cov[1, 1]))
        lo, hi = np.clip([b - t * se_b, b + t * se_b], -1.0, 1.0)
        cos_phi = np.sqrt(max(1.0 - b * b, 1e-300))
        grad = np.array([1.0 / cos_phi, a * b / cos_phi**3])  # dc/da, dc/db
        se_c = float(np.sqrt(grad @ cov @ grad))
        out.update(
            phi_deg_lo_ols=float(np.degrees(np.arcsin(lo))),
            phi_deg_hi_ols=float(np.degrees(np.arcsin(hi))),
            c_lo_ols=c - t * se_c,
            c_hi_ols=c + t * se_c,
            c_over_p_lo_ols=(c - t * se_c) / p_mean,
            c_over_p_hi_ols=(c + t * se_c) / p_mean,
        )
    else:
        for name in ("phi_deg", "c", "c_over_p"):
            out[f"{name}_lo_ols"] = out[f"{name}_hi_ols"] = nan
    # replicates: one line per seed, the spread of the per-seed values
    per_seed = []
    if seed is not None:
        for s in np.unique(seed):
            m = seed == s
            if m.sum() >= 2 and np.ptp(p[m]) > 0:
                sa, sb, _, _ = _line_fit(p[m], half_q[m])
                sphi, sc = _phi_c(sa, sb)
                per_seed.append((sphi, sc, sc / float(np.mean(p[m]))))
    out["n_seeds"] = len(per_seed)
    values = np.array(per_seed, dtype=float).reshape(-1, 3)
    for k, name in enumerate(("phi_deg", "c", "c_over_p")):
        if len(per_seed) >= 2:
            v = values[:, k]
            half = float(stats.t.ppf(0.5 + 0.5 * confidence, len(v) - 1)) * np.std(v, ddof=1)
            half /= np.sqrt(len(v))
            out[f"{name}_mean_seeds"] = float(np.mean(v))
            out[f"{name}_lo_seeds"] = float(np.mean(v)) - half
            out[f"{name}_hi_seeds"] = float(np.mean(v)) + half
        else:
            out[f"{name}_mean_seeds"] = out[f"{name}_lo_seeds"] = out[f"{name}_hi_seeds"] = nan
    return out


def circle_tangent_radius(p: np.ndarray, phi_deg: float, c: float) -> np.ndarray:
    """Radius q/2 (N/m) of the Mohr circle centred at ``p`` (N/m) tangent to the envelope
    tau = c + sigma tan(phi): c cos(phi) + p sin(phi)."""
    phi = np.radians(phi_deg)
    return c * np.cos(phi) + np.asarray(p, dtype=float) * np.sin(phi)
