"""Local strain between two snapshots and the inclination of a shear band (STUDY section 10).

Local strain: the grain centres of the earlier snapshot are triangulated (Delaunay,
scipy.spatial); in each triangle the displacement is linear in the three nodes' values, so its
gradient grad(u) is constant and exact for any affine field. Small-strain tensor
eps = sym(grad u) on the earlier configuration, extension positive (the continuum convention;
the stresses elsewhere are compression positive):

- volumetric strain eps_vol = eps_xx + eps_yy;
- deviatoric (maximum shear) strain gamma_max / 2 = sqrt((eps_xx - eps_yy)^2 / 4 + eps_xy^2);
- rotation of the triangle (continuum spin) (du_y/dx - du_x/dy) / 2.

Per-grain values are the area-weighted mean over the triangles the grain is a node of.
Triangles of the boundary whose longest edge exceeds ``max_edge`` (a few grain diameters) are
dropped: they span the concave parts of the outline, not grains.

Shear band inclination (projection method): for each trial direction theta (degrees from the
x axis, the sigma3 direction of the biaxial test), the points are projected on the band
normal (-sin theta, cos theta) and binned in strips of width ``strip``; a band along theta
concentrates the strain in a few strips, so the area-weighted variance of the strip means is
largest there (strips holding less than half the median strip's weight, cut short by the
corners of the outline, are left out). The band angle is that maximiser, reported in
[0, 180); its inclination from the sigma3 direction is min(theta, 180 - theta) in [0, 90].
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay


def triangulate(x: np.ndarray, y: np.ndarray, max_edge: float | None = None) -> np.ndarray:
    """Delaunay triangles (k, 3) of the points (x, y) (m); with ``max_edge`` (m), triangles
    with a longer edge are dropped."""

    points = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    if points.shape[0] < 3:
        raise ValueError(f"a triangulation needs three or more points, got {points.shape[0]}")
    simplices = Delaunay(points).simplices
    if max_edge is not None:
        if not max_edge > 0:
            raise ValueError(f"max_edge = {max_edge} m: must be > 0")
        p = points[simplices]
        edges = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
        simplices = simplices[edges.max(axis=1) <= max_edge]
    return simplices


def triangle_gradients(
    x: np.ndarray, y: np.ndarray, ux: np.ndarray, uy: np.ndarray, triangles: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(displacement gradients (k, 2, 2) with [i, j] = d u_i / d x_j, signed areas (k,) m^2)
    of the linear interpolation of the nodal displacements (ux, uy) (m) on the triangles."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ux = np.asarray(ux, float)
    uy = np.asarray(uy, float)
    t = np.asarray(triangles)
    x0, x1, x2 = x[t[:, 0]], x[t[:, 1]], x[t[:, 2]]
    y0, y1, y2 = y[t[:, 0]], y[t[:, 1]], y[t[:, 2]]
    # [[dx1, dx2], [dy1, dy2]] maps the triangle's edge coordinates to positions
    dx1, dx2, dy1, dy2 = x1 - x0, x2 - x0, y1 - y0, y2 - y0
    det = dx1 * dy2 - dx2 * dy1
    if np.any(det == 0):
        raise ValueError("a triangle has zero area (collinear nodes)")
    grad = np.empty((t.shape[0], 2, 2))
    for row, u in enumerate((ux, uy)):
        du1 = u[t[:, 1]] - u[t[:, 0]]
        du2 = u[t[:, 2]] - u[t[:, 0]]
        grad[:, row, 0] = (du1 * dy2 - du2 * dy1) / det
        grad[:, row, 1] = (du2 * dx1 - du1 * dx2) / det
    return grad, 0.5 * det


def strain_measures(grad: np.ndarray) -> dict:
    """Small-strain measures of displacement gradients (k, 2, 2): ``eps_xx``, ``eps_yy``,
    ``eps_xy``, ``eps_vol``, ``eps_dev`` (gamma_max / 2), ``spin`` (rad), extension positive."""
    exx = grad[:, 0, 0]
    eyy = grad[:, 1, 1]
    exy = 0.5 * (grad[:, 0, 1] + grad[:, 1, 0])
    return {
        "eps_xx": exx,
        "eps_yy": eyy,
        "eps_xy": exy,
        "eps_vol": exx + eyy,
        "eps_dev": np.sqrt(0.25 * (exx - eyy) ** 2 + exy**2),
        "spin": 0.5 * (grad[:, 1, 0] - grad[:, 0, 1]),
    }


def to_nodes(triangles: np.ndarray, values: np.ndarray, area: np.ndarray, n: int) -> np.ndarray:
    """Area-weighted mean of per-triangle ``values`` over the triangles at each of ``n`` nodes
    (NaN for a node in no triangle)."""
    t = np.asarray(triangles)
    w = np.abs(np.asarray(area, float))
    weight = np.zeros(n)
    total = np.zeros(n)
    for k in range(3):
        np.add.at(weight, t[:, k], w)
        np.add.at(total, t[:, k], w * values)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(weight > 0, total / weight, np.nan)


def local_strain(
    x0: np.ndarray,
    y0: np.ndarray,
    x1: np.ndarray,
    y1: np.ndarray,
    max_edge: float | None = None,
) -> dict:
    """Local strain from grain centres at two instants (m): per triangle (``triangles``,
    ``area``, ``cx``, ``cy`` centroids and :func:`strain_measures`) and per grain
    (``grain_<measure>``), on the triangulation of the earlier positions."""
    x0 = np.asarray(x0, float)
    y0 = np.asarray(y0, float)
    tri = triangulate(x0, y0, max_edge)
    grad, area = triangle_gradients(x0, y0, np.asarray(x1) - x0, np.asarray(y1) - y0, tri)
    out = {"triangles": tri, "area": np.abs(area)}
    out["cx"] = x0[tri].mean(axis=1)
    out["cy"] = y0[tri].mean(axis=1)
    measures = strain_measures(grad)
    out.update(measures)
    for name, values in measures.items():
        out[f"grain_{name}"] = to_nodes(tri, values, area, x0.size)
    return out


def band_angle(
    x: np.ndarray,
    y: np.ndarray,
    value: np.ndarray,
    strip: float,
    weight: np.ndarray | None = None,
    angles_deg: np.ndarray | None = None,
    min_strip_fraction: float = 0.5,
) -> dict:
    """Direction of the strongest band of ``value`` (e.g. deviatoric strain) at points (x, y)
    (m) by the projection method (module docstring).

    ``strip``: strip width (m), about two grain diameters; ``weight``: per-point weights (areas;
    default 1); ``angles_deg``: trial directions (default 0 to 179.5 by 0.5);
    ``min_strip_fraction``: strips with less weight than this fraction of the median strip's
    are left out (the corners of the outline). Returns
    ``angle_deg`` in [0, 180), ``inclination_deg`` (from the x axis, [0, 90]), ``contrast``
    (the largest weighted variance of the strip means over the weighted variance of the values,
    0..1), ``centre_x``, ``centre_y`` (m, the weighted centroid of the points) and ``offset``
    (m, the position of the band's strongest strip along its normal through that centroid).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    value = np.asarray(value, float)
    w = np.ones_like(value) if weight is None else np.abs(np.asarray(weight, float))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(value) & np.isfinite(w)
    x, y, value, w = x[ok], y[ok], value[ok], w[ok]
    if not strip > 0:
        raise ValueError(f"band strip width = {strip} m: must be > 0")
    if value.size < 3:
        raise ValueError(f"band detection needs three or more points, got {value.size}")
    angles = np.arange(0.0, 180.0, 0.5) if angles_deg is None else np.asarray(angles_deg, float)
    mean = np.sum(w * value) / np.sum(w)
    total_var = np.sum(w * (value - mean) ** 2) / np.sum(w)
    xc = np.sum(w * x) / np.sum(w)
    yc = np.sum(w * y) / np.sum(w)
    best = (-1.0, 0.0, 0.0)
    for theta in angles:
        t = np.radians(theta)
        s = -(x - xc) * np.sin(t) + (y - yc) * np.cos(t)
        k = np.floor((s - s.min()) / strip).astype(np.int64)
        ws = np.bincount(k, weights=w)
        vs = np.bincount(k, weights=w * value)
        # strips cut short by the outline (corners) hold a few points and would win on noise
        filled = ws >= min_strip_fraction * np.median(ws[ws > 0])
        strip_mean = vs[filled] / ws[filled]
        between = np.sum(ws[filled] * (strip_mean - mean) ** 2) / np.sum(ws[filled])
        if between > best[0]:
            top = np.nonzero(filled)[0][np.argmax(strip_mean)]
            offset = s.min() + (top + 0.5) * strip
            best = (between, float(theta), float(offset))
    between, theta, offset = best
    return {
        "angle_deg": theta % 180.0,
        "inclination_deg": min(theta % 180.0, 180.0 - theta % 180.0),
        "contrast": between / total_var if total_var > 0 else float("nan"),
        "offset": offset,
        "centre_x": float(xc),
        "centre_y": float(yc),
    }


def band_predictions(phi_deg: float, psi_deg: float) -> dict:
    """Band inclinations (degrees from the sigma3 direction): Mohr-Coulomb 45 + phi/2, Roscoe
    45 + psi/2, Arthur 45 + (phi + psi)/4, for the friction and dilatancy angles (degrees)."""
    return {
        "mohr_coulomb_deg": 45.0 + 0.5 * phi_deg,
        "roscoe_deg": 45.0 + 0.5 * psi_deg,
        "arthur_deg": 45.0 + 0.25 * (phi_deg + psi_deg),
    }
