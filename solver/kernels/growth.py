"""Radius growth (radius expansion, STUDY section 9): every grain's radius times one common
factor, its mass and moment of inertia following at constant density.

One common factor keeps the grading's shape: the radii normalised by their mean are the same
before and after. Membrane particles (kind 1) keep their size.
"""

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def grow_radii(particles, factor, density, thickness):
    """Multiply the radius of every grain (kind 0) by ``factor`` (> 0, dimensionless) in place;
    mass m = rho pi r^2 t [kg] (``density`` rho kg/m^3, ``thickness`` t m), inertia m r^2 / 2
    [kg m^2] and the inverse masses follow. Returns the largest grain radius after, m."""
    radius = particles.radius
    largest = 0.0
    for i in range(radius.shape[0]):
        if particles.kind[i] != 0:
            continue
        r = radius[i] * factor
        radius[i] = r
        m = density * math.pi * r * r * thickness
        inertia = 0.5 * m * r * r
        particles.mass[i] = m
        particles.inertia[i] = inertia
        particles.inverse_mass[i, 0] = 1.0 / m
        particles.inverse_mass[i, 1] = 1.0 / m
        particles.inverse_mass[i, 2] = 1.0 / inertia
        if r > largest:
            largest = r
    return largest


@njit(cache=True, error_model="numpy")
def normal_spring_energy(particles, neighbours, walls, normal_stiffness):
    """Energy of the normal contact springs at the current radii, J: sum of k_n h^2 / 2 over
    every listed pair and every active wall with an overlap h > 0 (also the pairs that are not
    in contact at the last force evaluation: growth makes new overlaps)."""
    position = particles.position
    radius = particles.radius
    energy = 0.0
    for i in range(position.shape[0]):
        for b in range(neighbours.start[i], neighbours.start[i + 1]):
            j = neighbours.neighbour[b]
            dx = position[i, 0] - position[j, 0]
            dy = position[i, 1] - position[j, 1]
            overlap = radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy)
            if overlap > 0.0:
                energy += 0.5 * normal_stiffness * overlap * overlap
        for w in range(4):
            if walls.active[w] == 0:
                continue
            if w < 2:
                gap = (position[i, 0] - walls.position[w]) * (1.0 if w == 0 else -1.0)
            else:
                gap = (position[i, 1] - walls.position[w]) * (1.0 if w == 2 else -1.0)
            overlap = radius[i] - gap
            if overlap > 0.0:
                energy += 0.5 * normal_stiffness * overlap * overlap
    return energy
