"""Force evaluation: particle pairs from the neighbour list and particle-wall contacts.

Both call the one contact law in ``contact.py``. Forces accumulate in ``force`` [n, 3]
(Fx, Fy in N, torque in N m) in an order fixed by the particle indices, so results do not
depend on when the neighbour list was rebuilt.
"""

import math

import numpy as np
from numba import njit

from .contact import contact_force

# inward unit normals of the left, right, bottom, top walls
WALL_NORMAL_X = (1.0, -1.0, 0.0, 0.0)
WALL_NORMAL_Y = (0.0, 0.0, 1.0, -1.0)


@njit(cache=True, error_model="numpy")
def pair_forces(particles, neighbours, material, time_step, step_velocity, first_row, end_row):
    """Add the forces of the particle-particle contacts of rows ``first_row`` to
    ``end_row - 1`` of the neighbour list (all of them: 0, n); returns (dissipated J, max
    ratio, i).

    ``step_velocity`` [n, 3] is the mean velocity over the step (it increments the tangential
    springs); ``max ratio`` is the largest overlap over the smaller radius, ``i`` the
    particle with it. Row i adds to the forces of i and of its neighbours j > i only.
    """
    position = particles.position
    velocity = particles.eval_velocity
    displacement = step_velocity  # mean velocity over the step
    radius = particles.radius
    mass = particles.mass
    kind = particles.kind
    force = particles.force
    start = neighbours.start
    neighbour = neighbours.neighbour
    spring = neighbours.spring
    normal_out = neighbours.normal_force
    tangential_out = neighbours.tangential_force
    row_in_contact = neighbours.row_in_contact
    kn = material.normal_stiffness
    kt = material.tangential_stiffness
    gn = material.normal_damping
    gt = material.tangential_damping
    clip = material.clip_normal_force > 0.0
    friction_pp = material.friction_particle_particle
    friction_pm = material.friction_particle_membrane
    dissipated = 0.0
    worst = 0.0
    worst_particle = -1
    for i in range(first_row, end_row):
        # only what the distance test needs is loaded for every row; the rest of particle
        # i is loaded in the contact branch (fewer live registers, nothing loaded for rows
        # without contacts), and force[i] is written only when i touches something
        xi = position[i, 0]
        yi = position[i, 1]
        ri = radius[i]
        fxi = 0.0
        fyi = 0.0
        ti = 0.0
        touched = False
        # a row that touched nothing last time has no history to drop: at large N that
        # saves reading and writing three values per pair
        had_contact = row_in_contact[i] != 0
        for b in range(start[i], start[i + 1]):
            j = neighbour[b]
            dx = xi - position[j, 0]
            dy = yi - position[j, 1]
            rj = radius[j]
            reach = ri + rj
            dist2 = dx * dx + dy * dy
            if dist2 >= reach * reach:
                # apart (the contact opened or never closed): history dropped; writing
                # unconditionally is cheaper than testing each pair for anything to drop
                if had_contact:
                    spring[b] = 0.0
                    normal_out[b] = 0.0
                    tangential_out[b] = 0.0
                continue
            touched = True
            dist = math.sqrt(dist2)
            overlap = reach - dist
            inv_dist = 1.0 / dist
            nx = dx * inv_dist
            ny = dy * inv_dist
            smaller = min(ri, rj)
            if overlap > worst * smaller:  # divide only for a new maximum
                worst = overlap / smaller
                worst_particle = i if ri <= rj else np.int64(j)
            mi = mass[i]
            mj = mass[j]
            reduced = mi * mj / (mi + mj)
            dvx = velocity[i, 0] - velocity[j, 0]
            dvy = velocity[i, 1] - velocity[j, 1]
            vn = dvx * nx + dvy * ny
            vt = -dvx * ny + dvy * nx - (ri * velocity[i, 2] + rj * velocity[j, 2])
            friction = friction_pp if kind[i] == 0 and kind[j] == 0 else friction_pm
            ddx = displacement[i, 0] - displacement[j, 0]
            ddy = displacement[i, 1] - displacement[j, 1]
            vn_step = ddx * nx + ddy * ny
            vt_step = -ddx * ny + ddy * nx - (ri * displacement[i, 2] + rj * displacement[j, 2])
            fn, ft, new_spring, lost = contact_force(
                overlap,
                vn,
                vt,
                vn_step,
                vt_step,
                spring[b],
                tangential_out[b],
                reduced,
                kn,
                kt,
                gn,
                gt,
                friction,
                clip,
                time_step,
            )
            spring[b] = new_spring
            normal_out[b] = fn
            tangential_out[b] = ft
            dissipated += lost
            fx = fn * nx - ft * ny
            fy = fn * ny + ft * nx
            fxi += fx
            fyi += fy
            ti -= ri * ft
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= rj * ft
        row_in_contact[i] = touched
        if touched:
            force[i, 0] += fxi
            force[i, 1] += fyi
            force[i, 2] += ti
    return dissipated, worst, worst_particle


@njit(cache=True, error_model="numpy")
def wall_forces(particles, walls, candidates, candidate_start, material, time_step, step_velocity):
    """Add the forces of all particle-wall contacts (walls: infinite radius and mass).

    Only each wall's ``candidates`` (``candidates[candidate_start[w]:candidate_start[w+1]]``:
    the particles near it at the last list build) are checked.
    Fills ``walls.force`` (normal force the specimen exerts on each wall, N),
    ``walls.tangential_force`` and ``walls.contacts``. Returns (dissipated J, max ratio, i).
    """
    position = particles.position
    velocity = particles.eval_velocity
    displacement = step_velocity  # mean velocity over the step
    radius = particles.radius
    mass = particles.mass
    force = particles.force
    kn = material.normal_stiffness
    kt = material.tangential_stiffness
    gn = material.normal_damping
    gt = material.tangential_damping
    friction = material.friction_particle_wall
    clip = material.clip_normal_force > 0.0
    dissipated = 0.0
    worst = 0.0
    worst_particle = -1
    for w in range(4):
        walls.force[w] = 0.0
        walls.tangential_force[w] = 0.0
        walls.contacts[w] = 0
        if walls.active[w] == 0:
            continue
        nx = WALL_NORMAL_X[w]
        ny = WALL_NORMAL_Y[w]
        line = walls.position[w]
        wall_speed = walls.inward_velocity[w]
        for i in candidates[candidate_start[w] : candidate_start[w + 1]]:
            ri = radius[i]
            gap = (position[i, 0] - line) * nx + (position[i, 1] - line) * ny
            # for the left/bottom walls gap = x - line, for right/top walls line - x
            overlap = ri - gap
            if overlap <= 0.0:
                if walls.spring[i, w] != 0.0 or walls.normal_force_pair[i, w] != 0.0:
                    walls.spring[i, w] = 0.0
                    walls.normal_force_pair[i, w] = 0.0
                    walls.tangential_force_pair[i, w] = 0.0
                continue
            if overlap > worst * ri:
                worst = overlap / ri
                worst_particle = np.int64(i)
            vn = velocity[i, 0] * nx + velocity[i, 1] * ny - wall_speed
            vt = -velocity[i, 0] * ny + velocity[i, 1] * nx - ri * velocity[i, 2]
            vn_step = displacement[i, 0] * nx + displacement[i, 1] * ny - wall_speed
            vt_step = -displacement[i, 0] * ny + displacement[i, 1] * nx - ri * displacement[i, 2]
            fn, ft, new_spring, lost = contact_force(
                overlap,
                vn,
                vt,
                vn_step,
                vt_step,
                walls.spring[i, w],
                walls.tangential_force_pair[i, w],
                mass[i],
                kn,
                kt,
                gn,
                gt,
                friction,
                clip,
                time_step,
            )
            walls.spring[i, w] = new_spring
            walls.normal_force_pair[i, w] = fn
            walls.tangential_force_pair[i, w] = ft
            dissipated += lost
            force[i, 0] += fn * nx - ft * ny
            force[i, 1] += fn * ny + ft * nx
            force[i, 2] -= ri * ft
            walls.force[w] += fn
            walls.tangential_force[w] += ft
            if fn > 0.0:
                walls.contacts[w] += 1
    return dissipated, worst, worst_particle
