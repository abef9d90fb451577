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
