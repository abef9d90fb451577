"""Flexible membranes: chains of particles tied by linear bonds and loaded by a pressure.

After Iwashita & Oda (2000); STUDY sections 3 and 7. Each chain runs from the bottom wall
(first particle) to the top wall (last particle), contiguous in the particle arrays. The
pressure on particle i is F_i = p t R (x_{i+1} - x_{i-1}) / 2 with R the rotation by 90
degrees towards the specimen: the exact pressure on the polygon through the chain centres,
split half to each end of every segment. Chain ends slide without friction on the walls.
"""

import math

from numba import njit

from .state import BOTTOM, PRESSURE


@njit(cache=True, error_model="numpy")
def bond_forces(particles, membranes, material, time_step):
    """Add the bond forces (spring in tension and compression plus a dashpot).

    Bond damping is -gamma_b m_ij v along the bond. Returns the energy dissipated, J.
    """
    position = particles.position
    velocity = particles.eval_velocity
    mass = particles.mass
    force = particles.force
    kb = material.bond_stiffness
    gb = material.bond_damping
    dissipated = 0.0
    for b in range(membranes.bond_i.shape[0]):
        i = membranes.bond_i[b]
        j = membranes.bond_j[b]
        dx = position[j, 0] - position[i, 0]
        dy = position[j, 1] - position[i, 1]
        length = math.sqrt(dx * dx + dy * dy)
        ux = dx / length
        uy = dy / length
        reduced = mass[i] * mass[j] / (mass[i] + mass[j])
        stretch_rate = (velocity[j, 0] - velocity[i, 0]) * ux + (
            velocity[j, 1] - velocity[i, 1]
        ) * uy
        tension = kb * (length - membranes.rest_length[b]) + gb * reduced * stretch_rate
        dissipated += gb * reduced * stretch_rate * stretch_rate * time_step
        force[i, 0] += tension * ux
        force[i, 1] += tension * uy
        force[j, 0] -= tension * ux
        force[j, 1] -= tension * uy
    return dissipated


@njit(cache=True, error_model="numpy")
def pressure_forces(particles, membranes, pressure, thickness, step_velocity, time_step):
    """Add the membrane pressure forces for pressure p [N/m] and thickness t [m].

    Stores each membrane particle's pressure force in ``particles.applied_force`` and
    returns the work they did over this step, by the trapezoidal rule on the step
    displacement ``step_velocity * time_step``, J.
    """
    position = particles.position
    force = particles.force
    applied = particles.applied_force
    displacement = step_velocity
    scale = 0.5 * pressure * thickness
    work = 0.0
    for c in range(membranes.chain_first.shape[0]):
        first = membranes.chain_first[c]
        last = membranes.chain_last[c]
        sign = membranes.orientation[c]
        for i in range(first, last + 1):
            before = max(i - 1, first)
            after = min(i + 1, last)
            tx = position[after, 0] - position[before, 0]
            ty = position[after, 1] - position[before, 1]
            fx = -sign * ty * scale
            fy = sign * tx * scale
            work += 0.5 * time_step * (fx + applied[i, 0]) * displacement[i, 0]
            work += 0.5 * time_step * (fy + applied[i, 1]) * displacement[i, 1]
            applied[i, 0] = fx
            applied[i, 1] = fy
            force[i, 0] += fx
            force[i, 1] += fy
    return work


@njit(cache=True, error_model="numpy")
def constrain_chain_ends(particles, membranes, walls, material, time_step, after_predictor):
    """Put each chain end on its wall (centre one membrane radius inside the wall line).

    The ends slide freely along the wall; their vertical motion is the wall's. Called after
    the predictor (positions; ``after_predictor`` keeps the ends' previous vertical velocity
    for their inertia in :func:`chain_end_reactions`) and after the corrector (velocities).
    """
    position = particles.position
    velocity = particles.velocity
    eval_velocity = particles.eval_velocity
    gear = particles.gear
    has_gear = gear.shape[1] > 0
    r_m = material.membrane_radius
    for c in range(membranes.chain_first.shape[0]):
        for end in range(2):
            if end == 0:
                i = membranes.chain_first[c]
                y = walls.position[2] + r_m
                vy = walls.inward_velocity[2]
            else:
                i = membranes.chain_last[c]
                y = walls.position[3] - r_m
                vy = -walls.inward_velocity[3]
            if after_predictor:
                membranes.end_velocity[c, end] = velocity[i, 1]
            position[i, 1] = y
            velocity[i, 1] = vy
            eval_velocity[i, 1] = vy
            particles.step_velocity[i, 1] = vy
            if has_gear:
                gear[0, i, 1] = y
                gear[1, i, 1] = vy * time_step
                for k in range(2, 6):
                    gear[k, i, 1] = 0.0


@njit(cache=True, error_model="numpy")
def chain_end_reactions(particles, membranes, time_step, walls):
    """Vertical force the walls exert on the chain ends so that they follow the walls, N.

    The reaction balances the other forces on the end; it is stored in
    ``membranes.end_reaction[c, 0 (bottom) / 1 (top)]`` and removed from the particles' forces
    (the ends have prescribed vertical motion). Returns the work the walls did on the ends
    over this step, J: the work against the other forces plus the ends' change of vertical
    kinetic energy (a servo wall changes speed; without that term the energy the ends gain
    would come from nowhere). On a pressure wall that work is internal: the ends
    ride on the wall, whose load does the work, and it is not counted.
    """
    force = particles.force
    velocity = particles.velocity
    mass = particles.mass
    work = 0.0
    for c in range(membranes.chain_first.shape[0]):
        for end in range(2):
            i = membranes.chain_first[c] if end == 0 else membranes.chain_last[c]
            v_new = velocity[i, 1]
            v_old = membranes.end_velocity[c, end]
            # the force that holds the end against the others: what the wall carries and its
            # servo sees (the inertia of the end is left out of it: with a stiff servo it
            # would feed back through the wall's own acceleration)
            membranes.end_reaction[c, end] = -force[i, 1]
            if walls.mode[BOTTOM + end] != PRESSURE:  # bottom, top
                work += 0.5 * mass[i] * (v_new * v_new - v_old * v_old)
                work -= force[i, 1] * v_new * time_step
            force[i, 1] = 0.0
    return work
