"""A minimal DEM step, written only to calibrate the benchmark on the machine it runs on.

``python -m benchmarks`` times it on the reference run next to biaxdem's own step, so that
a reader can tell the machine's floor for this problem from what biaxdem adds. It is the
step a hand-written code would take for the benchmark scene: velocity Verlet, the CSR
neighbour list with a skin, a linear spring-dashpot normal force clipped at zero, a
tangential spring with history, a Coulomb cap, four frictionless walls. It leaves out what
biaxdem's step does on top: the energy accounting (dissipation per contact, wall work), the
second-order damping velocity, the tangential spring's onset scaling, the overlap and drift
guards' reporting, the records of contact and wall forces per pair, Gear-5, membranes and
servo walls. Nothing in biaxdem calls it.
"""

import math

import numpy as np
from numba import njit

from solver.kernels.neighbours import build_neighbour_list


@njit(cache=True, error_model="numpy")
def _contacts(position, velocity, radius, mass, force, start, neighbour, spring, material):
    normal_stiffness, tangential_stiffness, normal_damping, tangential_damping = material[:4]
    friction, time_step = material[4], material[5]
    for i in range(radius.shape[0]):
        xi = position[i, 0]
        yi = position[i, 1]
        ri = radius[i]
        for b in range(start[i], start[i + 1]):
            j = neighbour[b]
            dx = xi - position[j, 0]
            dy = yi - position[j, 1]
            reach = ri + radius[j]
            dist2 = dx * dx + dy * dy
            if dist2 >= reach * reach:
                spring[b] = 0.0
                continue
            dist = math.sqrt(dist2)
            nx = dx / dist
            ny = dy / dist
            reduced = mass[i] * mass[j] / (mass[i] + mass[j])
            dvx = velocity[i, 0] - velocity[j, 0]
            dvy = velocity[i, 1] - velocity[j, 1]
            vn = dvx * nx + dvy * ny
            vt = -dvx * ny + dvy * nx - (ri * velocity[i, 2] + radius[j] * velocity[j, 2])
            fn = max(normal_stiffness * (reach - dist) - normal_damping * reduced * vn, 0.0)
            elongation = spring[b] + vt * time_step
            ft = -tangential_stiffness * elongation - tangential_damping * reduced * vt
            cap = friction * fn
            if abs(ft) > cap:
                ft = cap if ft > 0.0 else -cap
                elongation = -ft / tangential_stiffness
            spring[b] = elongation
            fx = fn * nx - ft * ny
            fy = fn * ny + ft * nx
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] -= ri * ft
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= radius[j] * ft


@njit(cache=True, error_model="numpy")
def _walls(position, velocity, radius, mass, force, wall, material):
    normal_stiffness, normal_damping = material[0], material[2]
    for i in range(radius.shape[0]):
        for w in range(4):
            axis = w // 2
            side = 1.0 if w % 2 == 0 else -1.0  # left/bottom push +, right/top push -
            overlap = radius[i] - side * (position[i, axis] - wall[w])
            if overlap > 0.0:
                push = (
                    normal_stiffness * overlap - normal_damping * mass[i] * side * velocity[i, axis]
                )
                force[i, axis] += side * max(push, 0.0)


@njit(cache=True, error_model="numpy")
def run_steps(
    n_steps, position, velocity, acceleration, radius, mass, inverse_mass, force, start,
    neighbour, spring, wall, wall_speed, reference, limit2, material, mid_step,
):  # fmt: skip
    """Advance up to ``n_steps`` steps; returns the steps done (fewer when a particle moved
    beyond sqrt(limit2) from ``reference`` after the drift of a step: rebuild the list and
    call again with ``mid_step`` True, which skips that drift)."""
    p = position.reshape(-1)
    v = velocity.reshape(-1)
    a = acceleration.reshape(-1)
    f = force.reshape(-1)
    w = inverse_mass.reshape(-1)
    time_step = material[5]
    half = 0.5 * time_step
    for s in range(n_steps):
        if not (mid_step and s == 0):
            for k in range(p.shape[0]):
                v[k] += half * a[k]
                p[k] += time_step * v[k]
            for k in range(4):
                wall[k] += (1.0 if k % 2 == 0 else -1.0) * wall_speed * time_step
            for i in range(radius.shape[0]):
                dx = position[i, 0] - reference[i, 0]
                dy = position[i, 1] - reference[i, 1]
                if dx * dx + dy * dy > limit2:
                    return s
        f[:] = 0.0
        _contacts(position, velocity, radius, mass, force, start, neighbour, spring, material)
        _walls(position, velocity, radius, mass, force, wall, material)
        for k in range(p.shape[0]):
            a[k] = f[k] * w[k]
            v[k] += half * a[k]
    return n_steps


class MinimalRun:
    """The minimal step on a copy of a warm :class:`solver.run.Simulation` of the benchmark
    scene (its particles, neighbour list, walls and material)."""

    def __init__(self, sim, wall_speed):
        self._build = build_neighbour_list
        p = sim.particles
        self.position = p.position.copy()
        self.velocity = p.velocity.copy()
        self.acceleration = p.acceleration.copy()
        self.radius = p.radius.copy()
        self.mass = p.mass.copy()
        self.kind = p.kind.copy()
        self.inverse_mass = p.inverse_mass.copy()
        self.force = np.zeros_like(self.position)
        self.wall = sim.walls.position.copy()
        self.wall_speed = float(wall_speed)
        self.skin = float(sim.skin)
        m = sim.material
        self.material = np.array(
            [
                m.normal_stiffness,
                m.tangential_stiffness,
                m.normal_damping,
                m.tangential_damping,
                m.friction_particle_particle,
                sim.dt,
            ]
        )
        nb = sim.neighbours
        self.start, self.neighbour, self.spring = nb.start, nb.neighbour, nb.spring.copy()
        self.reference = p.reference_position.copy()
        self.rebuilds = 0

    def advance(self, n_steps):
        done = 0
        mid_step = False
        while done < n_steps:
            done += run_steps(
                n_steps - done, self.position, self.velocity, self.acceleration, self.radius,
                self.mass, self.inverse_mass, self.force, self.start, self.neighbour,
                self.spring, self.wall, self.wall_speed, self.reference,
                0.25 * self.skin**2, self.material, mid_step,
            )  # fmt: skip
            mid_step = done < n_steps
            if mid_step:
                xy = np.ascontiguousarray(self.position[:, :2])
                self.start, self.neighbour, self.spring = self._build(
                    xy, self.radius, self.kind, self.skin, self.start, self.neighbour,
                    self.spring,
                )  # fmt: skip
                self.reference = xy
                self.rebuilds += 1

    def contacts(self):
        """Pairs in contact now."""
        count = 0
        for i in range(self.radius.shape[0]):
            for b in range(int(self.start[i]), int(self.start[i + 1])):
                j = int(self.neighbour[b])
                d = np.hypot(*(self.position[i, :2] - self.position[j, :2]))
                count += d < self.radius[i] + self.radius[j]
        return int(count)
