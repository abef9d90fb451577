"""Critical state of biaxial tests (STUDY section 10).

2D void ratio e = (1 - phi_A) / phi_A, phi_A the area fraction of the grains inside the
boundary. The end-of-shear state of a test is the mean over its last ``fraction`` of axial
strain (where q/p, e and the fabric should have stopped changing); the critical-state line
through those states over pressures and preparations is e_cs = Gamma - lambda ln(p / p_ref)
(least squares, p_ref = 1 kN/m so that Gamma is the void ratio there), and M = q/p at the end
of shear (its mean over tests). A test's state parameter psi_s = e - e_cs(p) is negative on
the dense side of the line, positive on the loose side; loose and dense tests converge to the
line when |psi_s| at the end is well below |psi_s| at the start.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

P_REF = 1000.0  # N/m, reference pressure of the critical-state line


def void_ratio(area_fraction: np.ndarray) -> np.ndarray:
    """2D void ratio e = (1 - phi_A) / phi_A of area fractions in (0, 1]."""
    phi = np.asarray(area_fraction, dtype=float)
    if np.any((phi <= 0) | (phi > 1)):
        raise ValueError("area fraction must lie in (0, 1] for a void ratio")
    return (1.0 - phi) / phi


def end_state(curve: pd.DataFrame, fraction: float = 0.2) -> dict:
    """Mean ``p``, ``q`` (N/m), ``q_over_p`` and void ratio ``e`` over the last ``fraction`` of
    the axial strain range of a stress-strain curve (columns eps_a, p, q, area_fraction)."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"end-state fraction = {fraction}: must lie in (0, 1]")
    eps = curve["eps_a"].to_numpy(dtype=float)
    last = eps >= (1.0 - fraction) * np.nanmax(eps)
    e = void_ratio(curve["area_fraction"].to_numpy(dtype=float)[last])
    p = curve["p"].to_numpy(dtype=float)[last]
    q = curve["q"].to_numpy(dtype=float)[last]
    return {
        "p_end": float(np.nanmean(p)),
        "q_end": float(np.nanmean(q)),
        "q_over_p_end": float(np.nanmean(q / p)),
        "e_end": float(np.nanmean(e)),
    }


def fit_csl(p: np.ndarray, e: np.ndarray, confidence: float = 0.95) -> dict:
    """Critical-state line e = Gamma - lambda ln(p / P_REF) through end states (p in N/m):
    ``Gamma``, ``lambda`` with interval bounds (``*_lo``, ``*_hi``), ``rms`` of e and
    ``n_states``."""
    p = np.asarray(p, dtype=float)
    e = np.asarray(e, dtype=float)
    ok = np.isfinite(p) & np.isfinite(e) & (p > 0)
    p, e = p[ok], e[ok]
    if p.size < 2 or np.ptp(p) == 0:
        raise ValueError(
            f"the critical-state line needs end states at two or more pressures, got "
            f"p = {np.unique(p).tolist()} N/m"
        )
    x = np.log(p / P_REF)
    fit = stats.linregress(x, e)
    dof = p.size - 2
    out = {
        "Gamma": float(fit.intercept),
        "lambda": float(-fit.slope),
        "n_states": int(p.size),
        "rms": float(np.sqrt(np.mean((e - (fit.intercept + fit.slope * x)) ** 2))),
    }
    if dof > 0:
        t = float(stats.t.ppf(0.5 + 0.5 * confidence, dof))
        out.update(
            Gamma_lo=out["Gamma"] - t * fit.intercept_stderr,
            Gamma_hi=out["Gamma"] + t * fit.intercept_stderr,
            lambda_lo=out["lambda"] - t * fit.stderr,
            lambda_hi=out["lambda"] + t * fit.stderr,
        )
    else:
        out.update(Gamma_lo=np.nan, Gamma_hi=np.nan, lambda_lo=np.nan, lambda_hi=np.nan)
    return out


def csl_void_ratio(p: np.ndarray, gamma: float, lam: float) -> np.ndarray:
    """e_cs(p) = Gamma - lambda ln(p / P_REF), p in N/m."""
    return gamma - lam * np.log(np.asarray(p, dtype=float) / P_REF)


def state_parameter(p: np.ndarray, e: np.ndarray, gamma: float, lam: float) -> np.ndarray:
    """psi_s = e - e_cs(p): negative dense of the critical-state line, positive loose."""
    return np.asarray(e, dtype=float) - csl_void_ratio(p, gamma, lam)
