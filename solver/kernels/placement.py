"""Placement kernels of the specimen generator (``solver.specimen``): random sequential
addition, the pair list of close disks, clamping into the box, the Gauss-Seidel overlap
removal and an all-pairs overlap count. Serial ``@njit(cache=True)`` functions on arrays (SI,
m), so that the result depends only on the inputs.
"""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def rsa_place(
    radius,
    x,
    y,
    start,
    trials,
    uniforms,
    x_lo,
    x_hi,
    y_lo,
    y_hi,
    cell_size,
    n_cx,
    n_cy,
    cell_head,
    cell_next,
    max_trials,
    clearance,
):
    """Random sequential addition of disks ``start..`` in the given order.

    Candidate centres come from ``uniforms`` (two per trial); a candidate is kept when it keeps
    the clearance to every disk already placed (found through the linked cell list
    ``cell_head``/``cell_next``, cells of side >= 2 r_max). Returns
    ``(next_disk, uniforms_used, trials_on_next_disk, status)``, status 0: all placed,
    1: uniforms exhausted (call again with more), 2: ``next_disk`` failed ``max_trials`` times.
    """
    n = radius.size
    used = 0
    i = start
    while i < n:
        if trials >= max_trials:
            return i, used, trials, 2
        if used + 2 > uniforms.size:
            return i, used, trials, 1
        r = radius[i]
        margin = r * (1.0 + 2.0 * clearance)
        cx = x_lo + margin + uniforms[used] * (x_hi - x_lo - 2.0 * margin)
        cy = y_lo + margin + uniforms[used + 1] * (y_hi - y_lo - 2.0 * margin)
        used += 2
        trials += 1
        ix = min(max(int((cx - x_lo) / cell_size), 0), n_cx - 1)
        iy = min(max(int((cy - y_lo) / cell_size), 0), n_cy - 1)
        free = True
        for jy in range(max(iy - 1, 0), min(iy + 2, n_cy)):
            for jx in range(max(ix - 1, 0), min(ix + 2, n_cx)):
                j = cell_head[jy * n_cx + jx]
                while j >= 0:
                    dx = cx - x[j]
                    dy = cy - y[j]
                    contact = (r + radius[j]) * (1.0 + 2.0 * clearance)
                    if dx * dx + dy * dy < contact * contact:
                        free = False
                        break
                    j = cell_next[j]
                if not free:
                    break
            if not free:
                break
        if free:
            x[i] = cx
            y[i] = cy
            c = iy * n_cx + ix
            cell_next[i] = cell_head[c]
            cell_head[c] = i
            i += 1
            trials = 0
    return i, used, trials, 0


@njit(cache=True)
def verlet_pairs(x, y, radius, x_lo, y_lo, width, height, skin):
    """All pairs (i < j) with surface gap below ``skin`` [m], by a cell grid of side
    2 r_max + skin. Returns ``(pair_i, pair_j)`` (int64 arrays)."""
    n = radius.size
    cell_size = 2.0 * radius.max() + skin
    n_cx = max(1, int(width / cell_size) + 1)
    n_cy = max(1, int(height / cell_size) + 1)
    head = -np.ones(n_cx * n_cy, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        ix = min(max(int((x[i] - x_lo) / cell_size), 0), n_cx - 1)
        iy = min(max(int((y[i] - y_lo) / cell_size), 0), n_cy - 1)
        c = iy * n_cx + ix
        cell[i] = c
        nxt[i] = head[c]
        head[c] = i
    # Two passes: count, then fill.
    pair_i = np.empty(0, dtype=np.int64)
    pair_j = np.empty(0, dtype=np.int64)
    count = 0
    for fill in range(2):
        if fill == 1:
            pair_i = np.empty(count, dtype=np.int64)
            pair_j = np.empty(count, dtype=np.int64)
            count = 0
        for i in range(n):
            ix = cell[i] % n_cx
            iy = cell[i] // n_cx
            for jy in range(max(iy - 1, 0), min(iy + 2, n_cy)):
                for jx in range(max(ix - 1, 0), min(ix + 2, n_cx)):
                    j = head[jy * n_cx + jx]
                    while j >= 0:
                        if j > i:
                            dx = x[i] - x[j]
                            dy = y[i] - y[j]
                            reach = radius[i] + radius[j] + skin
                            if dx * dx + dy * dy < reach * reach:
                                if fill == 1:
                                    pair_i[count] = i
                                    pair_j[count] = j
                                count += 1
                        j = nxt[j]
    return pair_i, pair_j


@njit(cache=True)
def clamp_to_box(x, y, radius, i, x_lo, x_hi, y_lo, y_hi, clearance):
    """Move disk i inside [x_lo, x_hi] x [y_lo, y_hi]; True when it had to move."""
    r = radius[i]
    detect = r * (1.0 + clearance)
    target = r * (1.0 + 2.0 * clearance)
    moved = False
    if x[i] - x_lo < detect:
        x[i] = x_lo + target
        moved = True
    elif x_hi - x[i] < detect:
        x[i] = x_hi - target
        moved = True
    if y[i] - y_lo < detect:
        y[i] = y_lo + target
        moved = True
    elif y_hi - y[i] < detect:
        y[i] = y_hi - target
        moved = True
    return moved


@njit(cache=True)
def relax_overlaps(x, y, radius, x_lo, x_hi, y_lo, y_hi, clearance, skin, max_sweeps):
    """Remove all overlaps of disks ``radius`` [m] at centres x, y [m] (updated in place).

    Gauss-Seidel projection: a pair closer than (r_i + r_j)(1 + clearance) is pushed apart to
    (r_i + r_j)(1 + 2 clearance), disk i moving the share r_j^2 / (r_i^2 + r_j^2) (small disks
    move more), and each disk is clamped inside the box. Stops after a sweep that moved
    nothing: then every pair is at least (r_i + r_j)(1 + clearance) apart, exactly. The Verlet
    list (surface gap < skin) is rebuilt when a disk has moved skin/4 since the last build.
    Returns the number of sweeps, or -1 when ``max_sweeps`` did not suffice.
    """
    n = radius.size
    width = x_hi - x_lo
    height = y_hi - y_lo
    for i in range(n):
        clamp_to_box(x, y, radius, i, x_lo, x_hi, y_lo, y_hi, clearance)
    pair_i, pair_j = verlet_pairs(x, y, radius, x_lo, y_lo, width, height, skin)
    x_build = x.copy()
    y_build = y.copy()
    limit = (0.25 * skin) ** 2
    area = radius * radius
    for sweep in range(max_sweeps):
        moves = 0
        for p in range(pair_i.size):
            i = pair_i[p]
            j = pair_j[p]
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            reach = radius[i] + radius[j]
            detect = reach * (1.0 + clearance)
            d2 = dx * dx + dy * dy
            if d2 < detect * detect:
                d = math.sqrt(d2)
                if d > 0.0:
                    nx = dx / d
                    ny = dy / d
                else:  # coincident centres: any fixed direction keeps it deterministic
                    nx = 1.0
                    ny = 0.0
                push = reach * (1.0 + 2.0 * clearance) - d
                share_i = area[j] / (area[i] + area[j])
                x[i] += nx * push * share_i
                y[i] += ny * push * share_i
                x[j] -= nx * push * (1.0 - share_i)
                y[j] -= ny * push * (1.0 - share_i)
                clamp_to_box(x, y, radius, i, x_lo, x_hi, y_lo, y_hi, clearance)
                clamp_to_box(x, y, radius, j, x_lo, x_hi, y_lo, y_hi, clearance)
                moves += 1
        for i in range(n):
            if clamp_to_box(x, y, radius, i, x_lo, x_hi, y_lo, y_hi, clearance):
                moves += 1
        if moves == 0:
            return sweep + 1
        moved2 = 0.0
        for i in range(n):
            ddx = x[i] - x_build[i]
            ddy = y[i] - y_build[i]
            moved2 = max(moved2, ddx * ddx + ddy * ddy)
        if moved2 > limit:
            pair_i, pair_j = verlet_pairs(x, y, radius, x_lo, y_lo, width, height, skin)
            x_build[:] = x
            y_build[:] = y
    return -1


@njit(cache=True)
def overlap_count(x, y, radius, clearance=0.0):
    """Number of pairs with |x_i - x_j| < (r_i + r_j)(1 + clearance), and the largest overlap
    h = r_i + r_j - |x_i - x_j| [m] over all pairs (negative: the smallest gap). All pairs,
    O(n^2); for checks."""
    n = radius.size
    count = 0
    largest = -np.inf
    for i in range(n):
        for j in range(i + 1, n):
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            reach = radius[i] + radius[j]
            d2 = dx * dx + dy * dy
            limit = reach * (1.0 + clearance)
            if d2 < limit * limit:
                count += 1
            h = reach - math.sqrt(d2)
            if h > largest:
                largest = h
    return count, largest
