"""Microscopic tests of the work-precision study: the head-on collision of two equal disks
(with and without the zero clip of the normal force) and the oblique disk-wall impact that
slides throughout, run step by step by the solver and measured against the closed forms of
:mod:`pipeline.numerics.theory`.
"""

from __future__ import annotations

import math
import time as wallclock
import warnings

import numpy as np
import pandas as pd

from pipeline.numerics.metrics import relative_error
from pipeline.numerics.study import time_step_list
from pipeline.numerics.theory import clipped_spring_dashpot, oblique_wall_impact, spring_dashpot
from pipeline.scenarios import free_scene, material_block
from solver import Simulation


def _crossings(times, overlap):
    """Interpolated times where ``overlap`` first turns positive and last turns negative."""
    pos = np.nonzero(overlap > 0)[0]
    if pos.size == 0 or pos[0] == 0 or pos[-1] + 1 >= overlap.size:
        return math.nan, math.nan
    a, b = pos[0], pos[-1]
    t0 = times[a - 1] + (times[a] - times[a - 1]) * (-overlap[a - 1]) / (
        overlap[a] - overlap[a - 1]
    )
    t1 = times[b] + (times[b + 1] - times[b]) * overlap[b] / (overlap[b] - overlap[b + 1])
    return t0, t1


def _collide(scene, overlap_of, duration, max_steps=10_000_000):
    """Step a two-body scene one step at a time until the contact has opened and the bodies
    flew apart for max(20 steps, half a contact duration); returns (sim, times, overlaps,
    steps, wall seconds)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(scene)
    sim.start()
    dt = sim.dt
    times, overlaps = [0.0], [overlap_of(sim.particles.position)]
    ended = None
    touched = False
    n = 0
    t0 = wallclock.perf_counter()
    after = max(20, int(0.5 * duration / dt))
    while n < max_steps:
        sim.advance(1)
        n += 1
        h = overlap_of(sim.particles.position)
        times.append(n * dt)
        overlaps.append(h)
        touched = touched or h > 0
        if ended is None and touched and h < 0:
            ended = n
        if ended is not None and n - ended >= after:
            break
    seconds = wallclock.perf_counter() - t0
    return sim, np.array(times), np.array(overlaps), n, seconds


def two_disk_collision(config: dict, micro: dict, integrator: str, dt: float, clip: bool) -> dict:
    """Head-on collision of two equal disks (radius ``micro.radius``) approaching at the
    relative speed ``micro.speed``; measured restitution and contact duration (overlap
    crossings interpolated between steps) against the closed form."""
    r = float(micro["radius"])
    v = float(micro["speed"])
    mat = material_block(config, clip_normal_force=bool(clip))
    gap_time = 1.0e-5  # s of free flight before the contact: its phase is not a step boundary
    x0 = r + 0.5 * v * gap_time
    particles = {"x": [-x0, x0], "y": [0.0, 0.0], "radius": [r, r], "vx": [0.5 * v, -0.5 * v]}
    box = {"left": -0.1, "right": 0.1, "bottom": -0.1, "top": 0.1}
    scene = free_scene(mat, particles, box, integrator, dt)
    m = mat["density"] * math.pi * r * r * mat["thickness"]
    sd = spring_dashpot(mat["normal_stiffness"], 0.5 * m, mat["normal_damping"])
    if clip:
        exact = clipped_spring_dashpot(mat["normal_stiffness"], 0.5 * m, mat["normal_damping"])
        exact_e, exact_t = exact["restitution"], exact["duration"]
    else:
        exact_e, exact_t = sd.restitution, sd.duration

    def overlap(p):
        return 2 * r - (p[1, 0] - p[0, 0])

    sim, times, h, steps, seconds = _collide(scene, overlap, sd.duration)
    t_in, t_out = _crossings(times, h)
    vel = sim.particles.velocity
    e = (vel[1, 0] - vel[0, 0]) / v
    return {
        "restitution": float(e),
        "restitution_exact": exact_e,
        "duration": float(t_out - t_in),
        "duration_exact": exact_t,
        "steps": int(steps),
        "loop_seconds": seconds,
        "dt_c": sim.dt_c,
    }


def disk_wall_impact(config: dict, micro: dict, integrator: str, dt: float) -> dict:
    """Oblique impact of one disk on the bottom wall, undamped in the normal direction
    (e = 1 exactly, so the clip plays no part) with wall friction ``micro.friction``, at the
    incidence v_t / v_n = ``micro.tangential_ratio`` (sliding throughout); measured rebound
    tangential velocity, spin and normal velocity against ``oblique_wall_impact``."""
    r = float(micro["radius"])
    vn = float(micro["speed"])
    vt = float(micro["tangential_ratio"]) * vn
    mu = float(micro["friction"])
    friction = {"particle_particle": 0.0, "particle_wall": mu, "particle_membrane": 0.0}
    mat = material_block(config, normal_damping=0.0, friction=friction)
    gap_time = 1.0e-5
    particles = {"x": [0.0], "y": [r + vn * gap_time], "radius": [r], "vx": [vt], "vy": [-vn]}
    box = {"left": -0.1, "right": 0.1, "bottom": 0.0, "top": 0.1}
    scene = free_scene(mat, particles, box, integrator, dt)
    m = mat["density"] * math.pi * r * r * mat["thickness"]
    sd = spring_dashpot(mat["normal_stiffness"], m, 0.0)
    exact = oblique_wall_impact(
        vn, vt, 0.0, r, mu, 1.0, mat["normal_stiffness"], mat["tangential_stiffness"]
    )
    if not exact["sliding"]:
        raise ValueError(
            f"numerics_study.accuracy.micro: v_t/v_n = {vt / vn:g} does not slide throughout "
            f"for mu = {mu} (need > {3 * mu * 2:g})"
        )

    def overlap(p):
        return r - p[0, 1]

    sim, times, h, steps, seconds = _collide(scene, overlap, sd.duration)
    vel = sim.particles.velocity[0]
    return {
        "tangential_velocity": float(vel[0]),
        "tangential_velocity_exact": exact["tangential_velocity"],
        "spin": float(vel[2]),
        "spin_exact": exact["spin"],
        "normal_velocity": float(vel[1]),
        "normal_velocity_exact": exact["normal_velocity"],
        "steps": int(steps),
        "loop_seconds": seconds,
        "dt_c": sim.dt_c,
    }


MICRO_METRICS = {
    # metric: (test, measured key, exact key)
    "pair_restitution": ("pair", "restitution", "restitution_exact"),
    "pair_duration": ("pair", "duration", "duration_exact"),
    "pair_clipped_restitution": ("pair_clipped", "restitution", "restitution_exact"),
    "pair_clipped_duration": ("pair_clipped", "duration", "duration_exact"),
    "wall_tangential_velocity": ("wall", "tangential_velocity", "tangential_velocity_exact"),
    "wall_spin": ("wall", "spin", "spin_exact"),
    "wall_normal_velocity": ("wall", "normal_velocity", "normal_velocity_exact"),
}


def micro_table(config: dict) -> pd.DataFrame:
    """Every microscopic test for every integrator and time step: a tidy frame, one row per
    (integrator, time step, metric) with the measured and exact value and the error."""
    ns = config["numerics_study"]
    acc = ns["accuracy"]
    micro = acc["micro"]
    r = float(micro["radius"])
    mat = config["material"]
    dt_c = 2.0 * math.sqrt(
        mat["density"] * math.pi * r * r * mat["thickness"] / mat["normal_stiffness"]
    )
    rows = []
    for integrator in ns["integrators"]:
        for step in time_step_list(acc, dt_c):
            dt = step["time_step"]
            results = {
                "pair": two_disk_collision(config, micro, integrator, dt, clip=False),
                "pair_clipped": two_disk_collision(config, micro, integrator, dt, clip=True),
                "wall": disk_wall_impact(config, micro, integrator, dt),
            }
            for metric, (test, key, exact_key) in MICRO_METRICS.items():
                res = results[test]
                rows.append(
                    {
                        "scale": "micro",
                        "test": test,
                        "integrator": integrator,
                        "time_step_label": step["label"],
                        "time_step": dt,
                        "dt_over_dtc": dt / res["dt_c"],
                        "metric": metric,
                        "value": res[key],
                        "reference": res[exact_key],
                        "error": relative_error(res[key], res[exact_key]),
                        "steps": res["steps"],
                        "loop_seconds": res["loop_seconds"],
                    }
                )
    return pd.DataFrame(rows)
