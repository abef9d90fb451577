"""Numerical accuracy and stability of the integrators (docs/numerics.md).

Two studies, both driven by the ``numerics_study`` block of the config:

*Work-precision* (rule ``accuracy``): for velocity Verlet and Gear-5 (alpha0 = 3/16, 3/20)
and time steps from dt_c/5 to dt_c/500 plus the paper's 1e-7 s,

- microscopic errors against closed-form solutions: a head-on collision of two equal disks
  (linear spring-dashpot, STUDY section 7: restitution coefficient and contact duration; with
  ``clip_normal_force`` false the solution is exact, with the clip the contact ends where
  F_n = 0, also in closed form) and an oblique disk-wall impact that slides throughout (the
  tangential impulse is mu times the normal impulse: rebound tangential velocity and spin);
- macroscopic errors of a small scenario-1 compaction against a reference run at a much
  smaller time step: the bottom-wall force curve F(u) (relative L2 difference on a common u
  grid), its final value, and the area fraction at which the force network forms; beside them
  the same quantities between replicate specimens (seed spread) and between the reference and
  a run perturbed at round-off level (the chaos floor: below it no time step can be judged);
- the run time of each configuration (``wall_clock_s`` of the run store; best of repeats).

*Stability map* (rule ``stability``): small systems under variations of the material,
loading and geometry, run for each integrator and dt/dt_c; each cell is stable, stopped by a
guard (with its message), refused, or blown up without a guard stop (NaN/inf, an overlap above
the guard bound, grains out of the specimen). The last must never happen: ``check_map``.
The largest stable dt/dt_c is compared with the linear stability of one contact
(``stability_limit``: spectral radius of the integrator's one-step map of a damped
oscillator, exactly as the solver implements it).

SI units throughout (m, s, kg, N). Everything here is plain functions on dicts, numpy arrays
and pandas frames; the rules call them through thin scripts in ``pipeline/scripts``.
"""

from __future__ import annotations

import copy
import functools
import itertools
import json
import math
import os
import shutil
import time as wallclock
import warnings
from dataclasses import dataclass
from math import comb
from pathlib import Path

import numpy as np
import pandas as pd

# --------------------------------------------------------------------------------------------
# integrators

INTEGRATORS = {
    "verlet": {"name": "verlet"},
    "gear5_316": {"name": "gear5", "alpha0": 0.1875},
    "gear5_320": {"name": "gear5", "alpha0": 0.15},
}
INTEGRATOR_NAMES = {
    "verlet": "velocity Verlet",
    "gear5_316": "Gear-5, alpha0 = 3/16",
    "gear5_320": "Gear-5, alpha0 = 3/20",
}
GEAR_ALPHA = (3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0)
SIDES = ("left", "right", "bottom", "top")
PAPER_N = 2658


def integrator_scene(label: str) -> dict:
    """The scene's ``integrator`` block of an integrator label (``verlet``, ``gear5_316``,
    ``gear5_320``)."""
    if label not in INTEGRATORS:
        raise ValueError(f"unknown integrator {label!r} (have {sorted(INTEGRATORS)})")
    return dict(INTEGRATORS[label])


def time_step_label(fraction: float | None = None, seconds: float | None = None) -> str:
    """Label of a time step: ``dt_c/20`` for a fraction 0.05 of dt_c, ``1e-07 s`` for an
    absolute step."""
    if fraction is not None:
        return f"dt_c/{1.0 / fraction:.4g}"
    return f"{seconds:.3g} s"


def time_step_list(accuracy: dict, dt_c: float) -> list[dict]:
    """The time steps of the sweep: ``{label, time_step (s), fraction (dt/dt_c)}``, from the
    config's fractions of ``dt_c`` and its absolute steps, largest first."""
    out = [
        {"label": time_step_label(fraction=f), "time_step": f * dt_c, "fraction": float(f)}
        for f in accuracy["time_step_fractions"]
    ]
    out += [
        {"label": time_step_label(seconds=s), "time_step": float(s), "fraction": s / dt_c}
        for s in accuracy.get("time_steps", [])
    ]
    return sorted(out, key=lambda d: -d["time_step"])


# --------------------------------------------------------------------------------------------
# closed-form contact mechanics (STUDY section 7)


@dataclass(frozen=True)
class SpringDashpot:
    """Linear spring-dashpot contact F = k h - gamma m_ij v_n (unclipped).

    omega0 = sqrt(k/m_ij) [rad/s], eta = gamma/2 [1/s], omega = sqrt(omega0^2 - eta^2),
    duration t_c = pi/omega [s] (overlap back to zero), restitution e = exp(-eta t_c),
    critical_damping gamma = 2 omega0 [1/s].
    """

    omega0: float
    eta: float
    omega: float
    duration: float
    restitution: float
    critical_damping: float


def spring_dashpot(stiffness: float, reduced_mass: float, damping: float) -> SpringDashpot:
    """Closed form of one linear spring-dashpot collision (``damping`` = gamma in 1/s, the
    solver's convention F = -gamma m_ij v). Raises ValueError when overdamped (no rebound)."""
    omega0 = math.sqrt(stiffness / reduced_mass)
    eta = 0.5 * damping
    if eta >= omega0:
        raise ValueError(f"gamma = {damping} 1/s is at or above critical 2 omega0 = {2 * omega0}")
    omega = math.sqrt(omega0 * omega0 - eta * eta)
    duration = math.pi / omega
    return SpringDashpot(omega0, eta, omega, duration, math.exp(-eta * duration), 2.0 * omega0)


def clipped_spring_dashpot(stiffness: float, reduced_mass: float, damping: float) -> dict:
    """Closed form with the normal force clipped at zero (no cohesion).

    The overlap follows h = (v/omega) exp(-eta t) sin(omega t) until F_n = k h + gamma m_ij dh/dt
    reaches zero, at omega t_f = pi - atan2(2 eta omega, omega0^2 - 2 eta^2); the disks then
    separate freely. Returns ``force_duration`` t_f [s], ``restitution`` -dh/dt(t_f)/v and
    ``duration`` (t_f plus the force-free time until the overlap is zero) [s].
    """
    sd = spring_dashpot(stiffness, reduced_mass, damping)
    eta, omega, omega0 = sd.eta, sd.omega, sd.omega0
    phase = math.pi - math.atan2(2.0 * eta * omega, omega0 * omega0 - 2.0 * eta * eta)
    t_f = phase / omega
    decay = math.exp(-eta * t_f)
    rate = decay * (math.cos(phase) - eta / omega * math.sin(phase))  # dh/dt / v
    overlap = decay * math.sin(phase) / omega  # h / v
    restitution = -rate
    return {
        "force_duration": t_f,
        "restitution": restitution,
        "duration": t_f + overlap / restitution,
    }


def oblique_wall_impact(
    normal_speed: float,
    tangential_speed: float,
    spin: float,
    radius: float,
    friction: float,
    restitution: float,
    normal_stiffness: float,
    tangential_stiffness: float,
) -> dict:
    """Rebound of a disk (I = m r^2 / 2) from the bottom wall when it slides throughout.

    Incoming velocity (tangential_speed, -normal_speed) m/s, ``spin`` rad/s counter-clockwise.
    The slip at the contact point is s = v_t + omega r; the friction impulse is
    -mu J_n sign(s) with J_n = m v_n (1 + e), so v_t' = v_t - mu (1 + e) v_n sign(s) and
    omega' = omega - 2 mu (1 + e) v_n sign(s) / r. That holds when the contact slides from the
    start (k_t |s| > mu k_n v_n: the spring force outgrows mu F_n) to the end (the slip keeps
    its sign: |s| > 3 mu (1 + e) v_n). Returns the rebound values and ``sliding`` (bool).
    """
    slip = tangential_speed + spin * radius
    sign = 1.0 if slip > 0 else -1.0
    impulse = friction * (1.0 + restitution) * normal_speed  # mu J_n / m, m/s
    sliding = (
        tangential_stiffness * abs(slip) > friction * normal_stiffness * normal_speed
        and abs(slip) > 3.0 * impulse
    )
    return {
        "tangential_velocity": tangential_speed - sign * impulse,
        "spin": spin - sign * 2.0 * impulse / radius,
        "normal_velocity": restitution * normal_speed,
        "sliding": bool(sliding),
    }


# --------------------------------------------------------------------------------------------
# linear stability of one contact (the integrators as the solver implements them)


def verlet_matrix(h, zeta: float) -> np.ndarray:
    """One-step map of the solver's velocity Verlet for x'' = -w^2 x - 2 zeta w v.

    State (x, v dt, a dt^2); h = w dt (a number or an array: the maps stacked, [..., 3, 3]).
    The damping force is evaluated at v(t) + a(t) dt (``eval_velocity``), as in
    ``solver.kernels.integrators.verlet_predict``.
    """
    h = np.asarray(h, float)
    m = np.zeros(h.shape + (3, 3))
    for k in range(3):
        x, v, a = np.eye(3)[k]
        v_half = v + 0.5 * a
        x_new = x + v_half
        e = v_half + 0.5 * a
        a_new = -h * h * x_new - 2.0 * zeta * h * e
        m[..., 0, k] = x_new
        m[..., 1, k] = v_half + 0.5 * a_new
        m[..., 2, k] = a_new
    return m


def gear_matrix(h, zeta: float, alpha0: float = 3.0 / 16.0) -> np.ndarray:
    """One-step map of the solver's six-value Gear predictor-corrector for the damped
    oscillator (scaled derivatives r_k = dt^k x^(k) / k!; forces at the predicted r0, r1);
    ``h`` a number or an array (maps stacked, [..., 6, 6])."""
    h = np.asarray(h, float)
    alpha = np.array(GEAR_ALPHA)
    alpha[0] = alpha0
    pascal = np.array([[comb(j, i) if j >= i else 0 for j in range(6)] for i in range(6)], float)
    c = np.zeros(h.shape + (6,))
    c[..., 0] = -0.5 * h * h
    c[..., 1] = -zeta * h
    c[..., 2] = -1.0
    corrector = np.eye(6) + alpha[:, None] * c[..., None, :]
    return corrector @ pascal


def spectral_radius(integrator: str, h, zeta: float):
    """Largest |eigenvalue| of the one-step map of ``integrator`` (a label) at h = w dt
    (a number, or an array of them)."""
    spec = integrator_scene(integrator)
    if spec["name"] == "verlet":
        m = verlet_matrix(h, zeta)
    else:
        m = gear_matrix(h, zeta, spec["alpha0"])
    rho = np.max(np.abs(np.linalg.eigvals(m)), axis=-1)
    return float(rho) if np.ndim(rho) == 0 else rho


@functools.lru_cache(maxsize=4096)
def stability_limit(
    integrator: str, zeta: float = 0.0, growth: float | None = None, steps: int | None = None
) -> float:
    """Largest w dt below which one linear contact (damping ratio ``zeta``) stays bounded.

    Strict (``growth`` None): the first w dt where the spectral radius exceeds 1 + 1e-9.
    Practical (``growth``, ``steps``): where the amplitude would grow by more than ``growth``
    within ``steps`` steps, rho^steps > growth. Found on a grid (step 0.002 up to 8) and
    refined by bisection; ``inf`` if bounded up to w dt = 8.
    """
    bound = 1.0 + 1e-9 if growth is None else float(growth) ** (1.0 / float(steps))
    grid = np.arange(1, 4001) * 0.002
    bad = np.nonzero(spectral_radius(integrator, grid, float(zeta)) > bound)[0]
    if bad.size == 0:
        return math.inf
    hi = float(grid[bad[0]])
    lo = hi - 0.002
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if spectral_radius(integrator, mid, float(zeta)) > bound:
            hi = mid
        else:
            lo = mid
    return lo


def contact_modes(scene: dict, radius: np.ndarray, kind: np.ndarray) -> list[dict]:
    """The single-contact vibration modes of a scene: ``{mode, omega (rad/s), zeta}``.

    Grains (m = rho pi r^2 t): the smallest grain on a wall (m_ij = m) and the two smallest
    grains together (m_ij = m1 m2/(m1 + m2)); with friction also the tangential modes
    (effective mass m/3 per disk with I = m r^2/2: w^2 = 3 k_t (1/m1 + 1/m2), zeta = 3 gamma_t
    / (2 w)). With membranes: the chain's alternating mode (w = 2 sqrt(k_b/m_m), zeta =
    gamma_b / w), a membrane particle on the smallest grain, and a membrane particle with its
    two bonds and one grain contact (w^2 = (4 k_b + k_n)/m_m). ``scene`` must be loaded
    (``solver.load_scene``: defaults filled).
    """
    from solver.scene import membrane_properties

    mat = scene["material"]
    rho, t = mat["density"], mat["thickness"]
    kn, kt = mat["normal_stiffness"], mat["tangential_stiffness"]
    gn, gt = mat["normal_damping"], mat["tangential_damping"]
    mu = mat["friction"]
    grains = np.sort(np.asarray(radius)[np.asarray(kind) == 0])
    m1 = rho * math.pi * grains[0] ** 2 * t
    m2 = rho * math.pi * grains[min(1, grains.size - 1)] ** 2 * t
    modes = []

    def add(name, omega, zeta):
        modes.append({"mode": name, "omega": float(omega), "zeta": float(zeta)})

    w = math.sqrt(kn / m1)
    add("grain-wall normal", w, gn / (2 * w))
    mij = m1 * m2 / (m1 + m2)
    w = math.sqrt(kn / mij)
    add("grain-grain normal", w, gn / (2 * w))
    if mu["particle_wall"] > 0:
        w = math.sqrt(3 * kt / m1)
        add("grain-wall tangential", w, 3 * gt / (2 * w))
    if mu["particle_particle"] > 0:
        w = math.sqrt(3 * kt * (1 / m1 + 1 / m2))
        add("grain-grain tangential", w, 3 * gt / (2 * w))
    if any(st["membranes"] for st in scene["stages"]) or np.any(np.asarray(kind) == 1):
        mem = membrane_properties(scene, grains)
        mm = mem["density"] * math.pi * mem["radius"] ** 2 * t
        kb, gb = mem["bond_stiffness"], mem["bond_damping"]
        w = 2 * math.sqrt(kb / mm)
        add("membrane chain", w, gb / w)
        mij = mm * m1 / (mm + m1)
        w = math.sqrt(kn / mij)
        add("membrane-grain normal", w, gn / (2 * w))
        w = math.sqrt((4 * kb + kn) / mm)
        add("membrane chain + contact", w, (2 * gb + gn) / (2 * w))
        if mu["particle_membrane"] > 0:
            w = math.sqrt(3 * kt * (1 / mm + 1 / m1))
            add("membrane-grain tangential", w, 3 * gt / (2 * w))
    return modes


def theory_limit(modes: list[dict], integrator: str, dt_c: float, **kw) -> dict:
    """Largest stable dt/dt_c of the single-contact theory: the minimum over ``modes`` of
    stability_limit(zeta)/omega, over ``dt_c`` [s]; ``kw`` as for ``stability_limit``.
    Returns ``{limit, mode, omega_dt}``: the ratio, the mode that sets it and its w dt."""
    best = {"limit": math.inf, "mode": None, "omega_dt": math.nan}
    for m in modes:
        h = stability_limit(integrator, round(m["zeta"], 12), **kw)
        ratio = h / m["omega"] / dt_c
        if ratio < best["limit"]:
            best = {"limit": ratio, "mode": m["mode"], "omega_dt": h}
    return best


# --------------------------------------------------------------------------------------------
# error metrics


def relative_error(value: float, exact: float) -> float:
    """|value - exact| / |exact| (NaN when either is not finite)."""
    if not (np.isfinite(value) and np.isfinite(exact)) or exact == 0:
        return math.nan
    return abs(value - exact) / abs(exact)


def force_curve(series: pd.DataFrame, grid: np.ndarray, side: str = "bottom") -> np.ndarray:
    """Wall force F(u) [N] of a run's series interpolated on the displacement ``grid`` [m]."""
    u = series[f"wall_{side}_displacement"].to_numpy(float)
    f = series[f"wall_{side}_force"].to_numpy(float)
    order = np.argsort(u, kind="stable")
    return np.interp(grid, u[order], f[order])


def curve_difference(curve: np.ndarray, reference: np.ndarray) -> float:
    """Relative L2 difference ||F - F_ref|| / ||F_ref|| of two curves on the same grid."""
    curve, reference = np.asarray(curve, float), np.asarray(reference, float)
    norm = math.sqrt(float(np.mean(reference**2)))
    if norm == 0 or not np.all(np.isfinite(curve)):
        return math.nan
    return math.sqrt(float(np.mean((curve - reference) ** 2))) / norm


def final_mean(curve: np.ndarray, fraction: float) -> float:
    """Mean of the last ``fraction`` of a curve on a uniform grid (the final force)."""
    curve = np.asarray(curve, float)
    k = max(1, int(round(fraction * curve.size)))
    return float(np.mean(curve[-k:]))


def jamming_area_fraction(series: pd.DataFrame, threshold: float, side: str = "bottom") -> float:
    """Area fraction at which the wall force first exceeds ``threshold`` [N], interpolated
    between records; NaN if it never does."""
    f = series[f"wall_{side}_force"].to_numpy(float)
    phi = series["area_fraction"].to_numpy(float)
    above = np.nonzero(f > threshold)[0]
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(phi[0])
    w = (threshold - f[k - 1]) / (f[k] - f[k - 1])
    return float(phi[k - 1] + w * (phi[k] - phi[k - 1]))


def pairwise_spread(values) -> float:
    """Mean pairwise relative difference of scalars: mean |a - b| / (|a| + |b|) * 2."""
    values = [float(v) for v in values if np.isfinite(v)]
    pairs = list(itertools.combinations(values, 2))
    if not pairs:
        return math.nan
    return float(np.mean([2 * abs(a - b) / (abs(a) + abs(b)) for a, b in pairs]))


def pairwise_curve_spread(curves) -> float:
    """Mean pairwise relative L2 difference of curves on one grid (normalised by the pair's
    mean norm): the seed spread matching ``curve_difference``."""
    out = []
    for a, b in itertools.combinations([np.asarray(c, float) for c in curves], 2):
        norm = 0.5 * (math.sqrt(float(np.mean(a**2))) + math.sqrt(float(np.mean(b**2))))
        if norm > 0:
            out.append(math.sqrt(float(np.mean((a - b) ** 2))) / norm)
    return float(np.mean(out)) if out else math.nan


# --------------------------------------------------------------------------------------------
# microscopic tests: two-disk collision and oblique disk-wall impact


def _material(config: dict, **override) -> dict:
    mat = copy.deepcopy(config["material"])
    out = {
        "density": float(mat["density"]),
        "thickness": float(mat["thickness"]),
        "normal_stiffness": float(mat["normal_stiffness"]),
        "tangential_stiffness": float(mat["tangential_stiffness"]),
        "normal_damping": float(mat["normal_damping"]),
        "tangential_damping": float(mat["tangential_damping"]),
        "friction": {k: float(v) for k, v in mat["friction"].items()},
        "clip_normal_force": bool(mat["clip_normal_force"]),
    }
    out.update(override)
    return out


def _free_scene(material, particles, box, integrator, dt):
    return {
        "name": "micro",
        "particles": particles,
        "material": material,
        "box": box,
        "integrator": integrator_scene(integrator),
        "time_step": float(dt),
        "allow_large_time_step": True,
        "progress": "none",
        "guards": {"max_overlap_fraction": 0.9, "energy_growth_fraction": 100.0},
        "stages": [{"name": "free", "stop": {"time": 1.0}}],
    }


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
    from solver import Simulation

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
    mat = _material(config, clip_normal_force=bool(clip))
    gap_time = 1.0e-5  # s of free flight before the contact: its phase is not a step boundary
    x0 = r + 0.5 * v * gap_time
    particles = {"x": [-x0, x0], "y": [0.0, 0.0], "radius": [r, r], "vx": [0.5 * v, -0.5 * v]}
    box = {"left": -0.1, "right": 0.1, "bottom": -0.1, "top": 0.1}
    scene = _free_scene(mat, particles, box, integrator, dt)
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
    mat = _material(config, normal_damping=0.0, friction=friction)
    gap_time = 1.0e-5
    particles = {"x": [0.0], "y": [r + vn * gap_time], "radius": [r], "vx": [vt], "vy": [-vn]}
    box = {"left": -0.1, "right": 0.1, "bottom": 0.0, "top": 0.1}
    scene = _free_scene(mat, particles, box, integrator, dt)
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
MACRO_METRICS = ("force_curve", "final_force", "jamming_area_fraction", "final_area_fraction")
# the metrics the recommendation is judged on (final_area_fraction is set by the walls in
# scenario 1, so its error is zero by construction; it is reported, not judged)
JUDGED_MACRO = ("force_curve", "final_force", "jamming_area_fraction")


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


# --------------------------------------------------------------------------------------------
# macroscopic test: a small scenario-1 compaction


def accuracy_geometry(config: dict) -> dict:
    """Box and wall displacement of the accuracy specimen: the study's box and displacement
    scaled by sqrt(n / specimen.n), so that the area fraction and strains stay the study's."""
    macro = config["numerics_study"]["accuracy"]["macro"]
    scale = math.sqrt(int(macro["n"]) / int(config["specimen"]["n"]))
    box = config["specimen"]["box"]
    x0, y0 = float(box["left"]), float(box["bottom"])
    return {
        "scale": scale,
        "box": {
            "left": x0,
            "right": x0 + scale * (float(box["right"]) - x0),
            "bottom": y0,
            "top": y0 + scale * (float(box["top"]) - y0),
        },
        "displacement": scale * float(config["scenarios"]["walls"]["displacement"]),
    }


def accuracy_specimen_params(config: dict, seed: int) -> dict:
    """Arguments of ``pipeline.runs.make_specimen`` for one accuracy specimen."""
    geo = accuracy_geometry(config)
    return {
        "seed": int(seed),
        "n": int(config["numerics_study"]["accuracy"]["macro"]["n"]),
        "box": geo["box"],
        "grading": config["specimen"].get("grading"),
        "density": float(config["material"]["density"]),
        "thickness": float(config["material"]["thickness"]),
    }


def study_config(config: dict, part: str) -> dict:
    """The parts of the workflow config that the ``part`` (``accuracy`` or ``stability``)
    of the numerics study reads: passed to its jobs as params, so that a change elsewhere in
    the config (the study's own time step, say) does not rerun them."""
    ns = config["numerics_study"]
    out = {k: copy.deepcopy(config[k]) for k in ("specimen", "material", "membrane")}
    num = config["numerics"]
    out["numerics"] = {
        "guards": copy.deepcopy(num["guards"]),
        "neighbour_skin": num["neighbour_skin"],
    }
    out["scenarios"] = {"walls": copy.deepcopy(config["scenarios"]["walls"])}
    if part == "stability":
        out["servo"] = copy.deepcopy(config["servo"])
        out["scenarios"]["membrane"] = copy.deepcopy(config["scenarios"]["membrane"])
    out["numerics_study"] = {"integrators": list(ns["integrators"]), part: copy.deepcopy(ns[part])}
    return out


def _guards(config: dict) -> dict:
    return {k: float(v) for k, v in config["numerics"]["guards"].items()}


def compaction_scene(
    config: dict, specimen_store: str, integrator: str, dt: float, seed: int
) -> dict:
    """Scenario-1 scene of the accuracy study: the four walls inward at ``macro.speed`` to
    the scaled displacement; ``macro.records`` records at the same simulated times for every
    time step (as nearly as an integer step count allows)."""
    macro = config["numerics_study"]["accuracy"]["macro"]
    geo = accuracy_geometry(config)
    speed = float(macro["speed"])
    u = geo["displacement"]
    duration = u / speed
    every = max(1, int(round(duration / (int(macro["records"]) * dt))))
    wall = {"mode": "velocity", "velocity": speed, "max_displacement": u}
    return {
        "name": f"accuracy {integrator} dt={dt:.4g} seed{seed}",
        "seed": int(seed),
        "particles": {"store": str(specimen_store)},
        "material": _material(config),
        "box": geo["box"],
        "gravity": [0.0, 0.0],
        "integrator": integrator_scene(integrator),
        "time_step": float(dt),
        "allow_large_time_step": True,
        "progress": "none",
        "neighbour": {"skin": float(config["numerics"]["neighbour_skin"])},
        "guards": _guards(config),
        "record": {"every_steps": every, "snapshot_stage_ends": False},
        "checkpoint": {"every_steps": 1_000_000_000},
        "stages": [
            {
                "name": "walls",
                "walls": {s: dict(wall) for s in SIDES},
                "stop": {"displacement": u, "wall": "bottom"},
            }
        ],
    }


def scene_dt_c(scene: dict) -> float:
    """The solver's critical time step of a scene [s] (``solver.scene.critical_time_step``)."""
    from solver.scene import critical_time_step, load_particles, load_scene

    sc = load_scene(scene)
    data = load_particles(sc)
    return critical_time_step(sc, data["radius"], data["kind"])[0]


def warm_up() -> None:
    """Load the solver's compiled kernels (numba cache) so that no timed run pays for it."""
    from solver import Simulation

    scene = {
        "particles": {"x": [0.0, 1.1e-3], "y": [0.0, 0.0], "radius": [5e-4, 5e-4]},
        "material": {
            "density": 2600.0,
            "normal_stiffness": 1.5e6,
            "tangential_stiffness": 1e6,
            "friction": {"particle_particle": 0.5},
        },
        "box": {"left": -0.01, "right": 0.01, "bottom": -0.01, "top": 0.01},
        "integrator": {"name": "verlet"},
        "time_step": 1e-6,
        "progress": "none",
        "stages": [{"name": "s", "stop": {"time": 1e-5}}],
    }
    for integ in ("verlet", "gear5_316"):
        scene["integrator"] = integrator_scene(integ)
        sim = Simulation(scene)
        sim.start()
        sim.run()


def run_timed(scene: dict, store: str, repeats: int = 1) -> dict:
    """Run a scene into ``store`` ``repeats`` times (runs are deterministic) and return the
    summary with the smallest ``wall_clock_s`` (status 'stopped' and the reason on a guard
    stop). The store holds the last run."""
    from solver import UnstableRunError, run_scene

    best = None
    for _ in range(max(1, int(repeats))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                summary = run_scene(scene, store, resume=False, progress="none")
            except UnstableRunError:
                summary = read_attrs(store)
        if best is None or summary["wall_clock_s"] < best["wall_clock_s"]:
            best = summary
        if summary.get("status") != "completed":
            break
    return {
        "status": best["status"],
        "stop_reason": best.get("stop_reason"),
        "steps": int(best["steps"]),
        "wall_clock_s": float(best["wall_clock_s"]),
    }


def read_attrs(path: str) -> dict:
    from pipeline.stores import read_attrs as _read

    return _read(path)


def run_sweep(config: dict, specimen_store: str, integrator: str, out_dir: str) -> pd.DataFrame:
    """The time-step sweep of one integrator on the first accuracy seed: one store per time
    step in ``out_dir`` and a frame of the runs (label, dt, dt/dt_c, status, steps, wall
    clock)."""
    acc = config["numerics_study"]["accuracy"]
    seed = int(acc["macro"]["seeds"][0])
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    warm_up()
    probe = compaction_scene(config, specimen_store, integrator, 1e-7, seed)
    dt_c = scene_dt_c(probe)
    rows = []
    for step in time_step_list(acc, dt_c):
        scene = compaction_scene(config, specimen_store, integrator, step["time_step"], seed)
        store = os.path.join(out_dir, f"{_safe(step['label'])}.zarr")
        res = run_timed(scene, store, acc["macro"]["timing_repeats"])
        rows.append(
            {
                "role": "sweep",
                "integrator": integrator,
                "seed": seed,
                "time_step_label": step["label"],
                "time_step": step["time_step"],
                "dt_over_dtc": step["time_step"] / dt_c,
                "store": store,
                **res,
            }
        )
        print(f"{integrator} {step['label']}: {res}", flush=True)
    return pd.DataFrame(rows)


def _safe(label: str) -> str:
    return label.replace("/", "_").replace(" ", "")


def run_reference(config: dict, specimen_store: str, out_dir: str) -> pd.DataFrame:
    """The reference run and the chaos-floor run (the reference time step changed by the
    relative ``floor_perturbation``) on the first accuracy seed."""
    macro = config["numerics_study"]["accuracy"]["macro"]
    ref = macro["reference"]
    seed = int(macro["seeds"][0])
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    warm_up()
    rows = []
    for role, dt in (
        ("reference", float(ref["time_step"])),
        ("floor", float(ref["time_step"]) * (1.0 + float(macro["floor_perturbation"]))),
    ):
        scene = compaction_scene(config, specimen_store, ref["integrator"], dt, seed)
        store = os.path.join(out_dir, f"{role}.zarr")
        res = run_timed(scene, store, 1)
        rows.append(
            {
                "role": role,
                "integrator": ref["integrator"],
                "seed": seed,
                "time_step_label": time_step_label(seconds=dt),
                "time_step": dt,
                "dt_over_dtc": dt / scene_dt_c(scene),
                "store": store,
                **res,
            }
        )
        print(f"{role}: {res}", flush=True)
    return pd.DataFrame(rows)


def run_spread(config: dict, specimen_store: str, seed: int, store: str) -> pd.DataFrame:
    """One run of the seed spread: ``macro.spread`` integrator and dt/dt_c on seed ``seed``."""
    spread = config["numerics_study"]["accuracy"]["macro"]["spread"]
    probe = compaction_scene(config, specimen_store, spread["integrator"], 1e-7, seed)
    dt = float(spread["time_step_fraction"]) * scene_dt_c(probe)
    scene = compaction_scene(config, specimen_store, spread["integrator"], dt, seed)
    Path(store).parent.mkdir(parents=True, exist_ok=True)
    warm_up()
    res = run_timed(scene, store, 1)
    print(f"spread seed {seed}: {res}", flush=True)
    return pd.DataFrame(
        [
            {
                "role": "spread",
                "integrator": spread["integrator"],
                "seed": int(seed),
                "time_step_label": time_step_label(fraction=float(spread["time_step_fraction"])),
                "time_step": dt,
                "dt_over_dtc": float(spread["time_step_fraction"]),
                "store": store,
                **res,
            }
        ]
    )


def macro_measures(store: str, grid: np.ndarray, final_fraction: float, threshold: float) -> dict:
    """The macroscopic quantities of one run store: F(u) on ``grid``, the final force, the
    jamming area fraction (force above ``threshold`` N) and the final area fraction."""
    from pipeline.stores import read_series

    series = read_series(store)
    curve = force_curve(series, grid)
    return {
        "curve": curve,
        "force_curve": curve,
        "final_force": final_mean(curve, final_fraction),
        "jamming_area_fraction": jamming_area_fraction(series, threshold),
        "final_area_fraction": float(series["area_fraction"].iloc[-1]),
        "u_end": float(series["wall_bottom_displacement"].iloc[-1]),
    }


def _metric_error(metric, measured, reference):
    if metric == "force_curve":
        return curve_difference(measured["curve"], reference["curve"])
    return relative_error(measured[metric], reference[metric])


def macro_table(config: dict, runs: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """Errors of every sweep run against the reference, the chaos floor and the seed spread.

    ``runs``: the frames of ``run_sweep``, ``run_reference`` and ``run_spread`` together.
    Returns (tidy frame, one row per run and metric; dict of floor and spread per metric).
    """
    macro = config["numerics_study"]["accuracy"]["macro"]
    geo = accuracy_geometry(config)
    grid = np.linspace(0.0, geo["displacement"], int(macro["grid_points"]))
    ref_row = runs[runs["role"] == "reference"].iloc[0]
    probe = macro_measures(ref_row["store"], grid, macro["final_fraction"], math.inf)
    threshold = float(macro["jam_force_fraction"]) * probe["final_force"]
    frac = float(macro["final_fraction"])
    ref = macro_measures(ref_row["store"], grid, frac, threshold)
    floor_row = runs[runs["role"] == "floor"].iloc[0]
    floor_m = macro_measures(floor_row["store"], grid, frac, threshold)
    spread_rows = runs[runs["role"] == "spread"]
    spread_m = [macro_measures(s, grid, frac, threshold) for s in spread_rows["store"]]
    bands = {}
    for metric in MACRO_METRICS:
        if metric == "force_curve":
            spread = pairwise_curve_spread([m["curve"] for m in spread_m])
        else:
            spread = pairwise_spread([m[metric] for m in spread_m])
        bands[metric] = {
            "floor": _metric_error(metric, floor_m, ref),
            "seed_spread": spread,
            "reference_value": None if metric == "force_curve" else ref[metric],
        }
    rows = []
    for _, run in runs[runs["role"] == "sweep"].iterrows():
        completed = run["status"] == "completed"
        measured = macro_measures(run["store"], grid, frac, threshold) if completed else None
        for metric in MACRO_METRICS:
            value = math.nan
            error = math.nan
            if completed:
                value = math.nan if metric == "force_curve" else measured[metric]
                error = _metric_error(metric, measured, ref)
            rows.append(
                {
                    "scale": "macro",
                    "test": "compaction",
                    "integrator": run["integrator"],
                    "time_step_label": run["time_step_label"],
                    "time_step": run["time_step"],
                    "dt_over_dtc": run["dt_over_dtc"],
                    "metric": metric,
                    "value": value,
                    "reference": bands[metric]["reference_value"],
                    "error": error,
                    "steps": run["steps"],
                    "wall_clock_s": run["wall_clock_s"],
                    "status": run["status"],
                    "stop_reason": run["stop_reason"],
                    "floor": bands[metric]["floor"],
                    "seed_spread": bands[metric]["seed_spread"],
                }
            )
    bands["jam_force_threshold"] = threshold
    bands["reference"] = {
        "integrator": ref_row["integrator"],
        "time_step": float(ref_row["time_step"]),
        "wall_clock_s": float(ref_row["wall_clock_s"]),
        "status": ref_row["status"],
    }
    return pd.DataFrame(rows), bands


def work_precision_table(micro: pd.DataFrame, macro: pd.DataFrame) -> pd.DataFrame:
    """One tidy table: micro and macro rows, each with the compaction run time (and steps)
    of its (integrator, time step): the cost axis of the work-precision diagram."""
    cost = macro.drop_duplicates(["integrator", "time_step_label"])[
        ["integrator", "time_step_label", "wall_clock_s", "steps", "status", "stop_reason"]
    ].rename(columns={"steps": "compaction_steps"})
    micro = micro.merge(cost, on=["integrator", "time_step_label"], how="left")
    micro = micro.rename(columns={"steps": "micro_steps"})
    macro = macro.rename(columns={"steps": "compaction_steps"})
    table = pd.concat([micro, macro], ignore_index=True, sort=False)
    cols = [
        "scale",
        "test",
        "metric",
        "integrator",
        "time_step_label",
        "time_step",
        "dt_over_dtc",
        "value",
        "reference",
        "error",
        "floor",
        "seed_spread",
        "wall_clock_s",
        "compaction_steps",
        "micro_steps",
        "status",
        "stop_reason",
    ]
    for c in cols:
        if c not in table:
            table[c] = np.nan
    return (
        table[cols]
        .sort_values(
            ["scale", "metric", "integrator", "time_step"], ascending=[False, True, True, False]
        )
        .reset_index(drop=True)
    )


def study_theory_limits(config: dict) -> dict:
    """Single-contact stability limit (strict, dt/dt_c) of each integrator for the study's
    material and smallest grain (two disks of ``micro.radius``): ``{integrator: {limit,
    mode}}``."""
    from solver.scene import load_scene

    micro = config["numerics_study"]["accuracy"]["micro"]
    r = float(micro["radius"])
    particles = {"x": [-2 * r, 2 * r], "y": [0.0, 0.0], "radius": [r, r]}
    box = {"left": -0.1, "right": 0.1, "bottom": -0.1, "top": 0.1}
    scene = load_scene(_free_scene(_material(config), particles, box, "verlet", 1e-7))
    modes = contact_modes(scene, np.array([r, r]), np.zeros(2, int))
    dt_c = scene_dt_c(scene)
    out = {}
    for integrator in config["numerics_study"]["integrators"]:
        lim = theory_limit(modes, integrator, dt_c)
        out[integrator] = {"limit": lim["limit"], "mode": lim["mode"]}
    return out


def recommend(table: pd.DataFrame, config: dict, bands: dict) -> dict:
    """The cheapest (integrator, time step) whose errors stay below the bounds.

    A configuration qualifies when its compaction completed, dt/dt_c is at most
    ``stability_margin`` times the integrator's single-contact stability limit for the
    study's material (``study_theory_limits``), and, for it and every smaller time step of
    the same integrator ("stays below"): every microscopic error <= tolerance and every
    judged macroscopic error <= max(tolerance, seed spread). Cheapest: the smallest run time
    estimated as steps x the integrator's time per step (its whole sweep's wall clock over
    its steps; a single short run's wall clock is dominated by fixed costs and by the load of
    the machine). The speed-up over ``accuracy.paper`` (Gear-5 at 1e-7 s) is given in
    measured wall clock, in estimated run time and in steps.
    """
    acc = config["numerics_study"]["accuracy"]
    tol = float(acc["tolerance"])
    margin = float(acc["stability_margin"])
    paper = acc["paper"]
    theory = study_theory_limits(config)
    per = []
    for (integ, label), g in table.groupby(["integrator", "time_step_label"]):
        micro = g[g["scale"] == "micro"]
        macro = g[(g["scale"] == "macro") & g["metric"].isin(JUDGED_MACRO)]
        completed = bool((macro["status"] == "completed").all()) and len(macro) > 0
        micro_ok = bool((micro["error"] <= tol).all()) and len(micro) > 0
        bounds = np.maximum(tol, macro["seed_spread"].fillna(0.0).to_numpy(float))
        macro_ok = completed and bool(np.all(macro["error"].to_numpy(float) <= bounds))
        ratio = float(macro["dt_over_dtc"].iloc[0]) if len(macro) else math.nan
        per.append(
            {
                "integrator": integ,
                "time_step_label": label,
                "time_step": float(g["time_step"].iloc[0]),
                "dt_over_dtc": ratio,
                "wall_clock_s": float(macro["wall_clock_s"].iloc[0]) if len(macro) else math.nan,
                "steps": int(macro["compaction_steps"].iloc[0]) if len(macro) else 0,
                "completed": completed,
                "accurate": micro_ok and macro_ok,
                "within_margin": bool(ratio <= margin * theory[integ]["limit"]),
                "micro_max_error": float(micro["error"].max()),
                "macro_errors": dict(
                    zip(macro["metric"], macro["error"].astype(float), strict=True)
                ),
            }
        )
    frame = pd.DataFrame(per)
    frame["stays_accurate"] = False
    for _, g in frame.groupby("integrator"):
        running = True
        for idx, row in g.sort_values("time_step").iterrows():  # from the smallest step up
            running = running and bool(row["accurate"])
            frame.loc[idx, "stays_accurate"] = running
    step_cost = {
        integ: float(g["wall_clock_s"].sum() / max(g["steps"].sum(), 1))
        for integ, g in frame[frame["completed"]].groupby("integrator")
    }
    frame["estimated_s"] = [
        row["steps"] * step_cost.get(row["integrator"], math.nan) for _, row in frame.iterrows()
    ]
    paper_rows = frame[
        (frame["integrator"] == paper["integrator"])
        & np.isclose(frame["time_step"], float(paper["time_step"]), rtol=1e-9)
    ]
    if paper_rows.empty:
        raise ValueError("numerics_study.accuracy.paper: that (integrator, time step) was not run")
    paper_row = paper_rows.iloc[0]
    good = frame[frame["stays_accurate"] & frame["within_margin"]]
    good = good.sort_values(["estimated_s", "wall_clock_s"])
    out = {
        "criterion": (
            f"compaction completed; dt/dt_c <= {margin:g} x the integrator's single-contact "
            f"stability limit; for this and every smaller time step of the integrator: every "
            f"microscopic error <= {tol:g} and every macroscopic error "
            f"({', '.join(JUDGED_MACRO)}) <= max({tol:g}, seed spread); cheapest = smallest "
            f"steps x time per step"
        ),
        "tolerance": tol,
        "stability_margin": margin,
        "theory_limits": {
            k: {"limit": _num(v["limit"]), "mode": v["mode"]} for k, v in theory.items()
        },
        "time_per_step_s": step_cost,
        "paper": {
            "integrator": paper_row["integrator"],
            "integrator_scene": integrator_scene(paper_row["integrator"]),
            "time_step": float(paper_row["time_step"]),
            "dt_over_dtc": float(paper_row["dt_over_dtc"]),
            "wall_clock_s": float(paper_row["wall_clock_s"]),
            "steps": int(paper_row["steps"]),
        },
        "seed_spread": {m: _num(bands[m]["seed_spread"]) for m in MACRO_METRICS},
        "chaos_floor": {m: _num(bands[m]["floor"]) for m in MACRO_METRICS},
        "reference": bands["reference"],
        "candidates": [
            _plain(
                {
                    k: row[k]
                    for k in (
                        "integrator",
                        "time_step_label",
                        "dt_over_dtc",
                        "steps",
                        "estimated_s",
                        "wall_clock_s",
                        "accurate",
                        "stays_accurate",
                        "within_margin",
                    )
                }
            )
            for _, row in frame.sort_values(["integrator", "time_step"]).iterrows()
        ],
    }
    if good.empty:
        out["recommended"] = None
        return out
    best = good.iloc[0]
    out["recommended"] = {
        "integrator": best["integrator"],
        "integrator_scene": integrator_scene(best["integrator"]),
        "time_step_label": best["time_step_label"],
        "time_step": float(best["time_step"]),
        "dt_over_dtc": float(best["dt_over_dtc"]),
        "allow_large_time_step": bool(best["dt_over_dtc"] > 0.1 * (1 + 1e-9)),
        "wall_clock_s": float(best["wall_clock_s"]),
        "steps": int(best["steps"]),
        "micro_max_error": float(best["micro_max_error"]),
        "macro_errors": {k: _num(v) for k, v in best["macro_errors"].items()},
        "speed_up_wall_clock": float(paper_row["wall_clock_s"] / best["wall_clock_s"]),
        "speed_up_estimated": float(paper_row["estimated_s"] / best["estimated_s"]),
        "speed_up_steps": float(paper_row["steps"] / best["steps"]),
    }
    return out


def _num(v):
    return None if v is None or not np.isfinite(v) else float(v)


# --------------------------------------------------------------------------------------------
# stability map


def stability_cases(config: dict) -> dict:
    """The stability cases of the config by name (``numerics_study.stability.cases``)."""
    cases = {}
    for case in config["numerics_study"]["stability"]["cases"]:
        if case["name"] in cases:
            raise ValueError(f"numerics_study.stability.cases: {case['name']!r} twice")
        cases[case["name"]] = {k: v for k, v in case.items() if k != "name"}
    return cases


def stability_specimen(config: dict, case: dict, seed: int) -> dict:
    """Particles (x, y, radius) and box of a stability case: ``stability.n`` disks of the
    study's grading in the study's box scaled to keep its area fraction, or, with
    ``radius_ratio``, radii log-uniform from the smallest grading radius to ``radius_ratio``
    times it (both ends present) in a box sized for the same area fraction."""
    from solver.specimen import generate_specimen, place_disks

    st = config["numerics_study"]["stability"]
    n = int(st["n"])
    box0 = config["specimen"]["box"]
    width0 = float(box0["right"]) - float(box0["left"])
    height0 = float(box0["top"]) - float(box0["bottom"])
    if case.get("radius_ratio"):
        rng = np.random.default_rng(int(seed))
        grading = config["specimen"].get("grading") or {}
        r_min = float(grading.get("radius_range", [5e-4, 3.5e-3])[0])
        ratio = float(case["radius_ratio"])
        radius = r_min * ratio ** rng.uniform(0.0, 1.0, n)
        radius[0], radius[1] = r_min, r_min * ratio
        # the study's area fraction: its disk area over its box
        study_fraction = 0.70
        area = float(np.sum(np.pi * radius**2)) / study_fraction
        width = math.sqrt(area * width0 / height0)
        box = {"left": 0.0, "right": width, "bottom": 0.0, "top": width * height0 / width0}
        x, y, _ = place_disks(radius, box, 1e-5, rng)
        return {"x": x, "y": y, "radius": radius, "box": box}
    scale = math.sqrt(n / int(config["specimen"]["n"]))
    box = {
        "left": 0.0,
        "right": scale * width0,
        "bottom": 0.0,
        "top": scale * height0,
    }
    sp = generate_specimen(
        n,
        int(seed),
        box=box,
        grading=config["specimen"].get("grading"),
        density=float(config["material"]["density"]),
        thickness=float(config["material"]["thickness"]),
    )
    return {"x": sp.x, "y": sp.y, "radius": sp.radius, "box": box}


def _smallest_pair_omega(material: dict, radius: np.ndarray) -> float:
    r = np.sort(radius)
    m1 = material["density"] * math.pi * r[0] ** 2 * material["thickness"]
    m2 = material["density"] * math.pi * r[1] ** 2 * material["thickness"]
    return math.sqrt(material["normal_stiffness"] * (m1 + m2) / (m1 * m2))


def stability_scene(
    config: dict, case_name: str, case: dict, specimen: dict, integrator: str, fraction: float
) -> dict:
    """Scene of one stability cell: the case's variation, at dt = ``fraction`` dt_c.

    Grain cases: stage ``compact`` (four walls inward at the case's speed to the study's
    displacement scaled with the box), then ``hold`` (walls fixed) for max(hold_time,
    hold_steps dt). Membrane cases: side walls replaced by membranes at once, the pressure of
    scenario 2 ramped in ``ramp_time`` on membranes and force-controlled top and bottom walls,
    then held for max(hold_time, hold_steps dt). dt_c is the solver's (it accounts for the
    membrane chain and membrane particles).
    """
    st = config["numerics_study"]["stability"]
    mat = _material(config)
    factor = float(case.get("stiffness_factor", 1.0))
    mat["normal_stiffness"] *= factor
    mat["tangential_stiffness"] *= factor
    if "friction" in case:
        mu = float(case["friction"])
        mat["friction"] = {
            k: mu for k in ("particle_particle", "particle_wall", "particle_membrane")
        }
    if "damping_ratio" in case:
        # gamma = 2 zeta omega0 of the stiffest normal contact (the two smallest grains)
        gamma = 2.0 * float(case["damping_ratio"]) * _smallest_pair_omega(mat, specimen["radius"])
        mat["normal_damping"] = gamma
        mat["tangential_damping"] = gamma
    membrane = {k: float(v) for k, v in config["membrane"].items()}
    membrane["bond_stiffness"] *= float(case.get("bond_stiffness_factor", 1.0))
    membrane["density"] *= float(case.get("membrane_density_factor", 1.0))
    box = dict(specimen["box"])
    width0 = float(config["specimen"]["box"]["right"]) - float(config["specimen"]["box"]["left"])
    u = float(config["scenarios"]["walls"]["displacement"]) * (box["right"] - box["left"]) / width0
    u *= float(case.get("displacement_factor", 1.0))
    speed = float(case.get("speed", st["speed"]))
    scene = {
        "name": f"stability {case_name} {integrator} dt={fraction:g}dt_c",
        "seed": int(st["seed"]),
        "particles": {
            "x": [float(v) for v in specimen["x"]],
            "y": [float(v) for v in specimen["y"]],
            "radius": [float(v) for v in specimen["radius"]],
        },
        "material": mat,
        "box": box,
        "gravity": [0.0, 0.0],
        "membrane": membrane,
        "integrator": integrator_scene(integrator),
        "time_step": 1.0e-7,
        "allow_large_time_step": True,
        "progress": "none",
        "neighbour": {"skin": float(config["numerics"]["neighbour_skin"])},
        "guards": _guards(config),
        "record": {"every_steps": 1, "snapshot_stage_ends": False},
        "checkpoint": {"every_steps": 1_000_000_000},
    }
    if case.get("membrane"):
        sc2 = config["scenarios"]["membrane"]
        servo = {
            "mode": "force",
            "servo_time": float(config["servo"]["time"]),
            "servo_max_speed": float(config["servo"]["max_speed"]),
        }
        ramp = float(st["ramp_time"])
        scene["stages"] = [
            {
                "name": "membrane",
                "membranes": True,
                "pressure": {"time": [0.0, ramp], "value": [0.0, float(sc2["pressure"])]},
                "walls": {"bottom": dict(servo), "top": dict(servo)},
                "stop": {"time": ramp + 1.0},  # set below, once dt is known
            }
        ]
        load_time = ramp
    else:
        wall = {"mode": "velocity", "velocity": speed, "max_displacement": u}
        scene["stages"] = [
            {
                "name": "compact",
                "walls": {s: dict(wall) for s in SIDES},
                "stop": {"displacement": u, "wall": "bottom"},
            },
            {"name": "hold", "walls": {s: {"mode": "fixed"} for s in SIDES}, "stop": {"time": 1.0}},
        ]
        load_time = u / speed
    dt_c = scene_dt_c(scene)
    dt = float(fraction) * dt_c
    hold = max(float(st["hold_time"]), int(st["hold_steps"]) * dt)
    scene["time_step"] = dt
    if case.get("membrane"):
        scene["stages"][0]["stop"] = {"time": load_time + hold}
    else:
        scene["stages"][1]["stop"] = {"time": hold}
    total_steps = (load_time + hold) / dt
    scene["record"]["every_steps"] = max(1, int(total_steps // int(st["records"])))
    return scene


# guard stop kinds, from the solver's stop_reason text (solver/run.py)
GUARD_KINDS = (
    ("overlap", "overlaps"),
    ("non-finite", "non-finite"),
    ("energy", "kinetic plus elastic energy grew"),
)
CATEGORIES = ("stable", "guard", "refused", "blown_up", "error")


def guard_kind(stop_reason: str | None) -> str | None:
    """``overlap``, ``non-finite`` or ``energy`` for a guard's stop_reason; ``other`` else."""
    if not stop_reason:
        return None
    for kind, text in GUARD_KINDS:
        if text in stop_reason:
            return kind
    return "other"


# series that must be finite in every record
CORE_SERIES = (
    "time",
    "step",
    "kinetic_translational",
    "kinetic_rotational",
    "elastic_energy",
    "work_external",
    "dissipated",
    "coordination_number",
    "max_contact_force",
    "max_overlap_ratio",
    "area_fraction",
)
FINAL_ARRAYS = (
    "x",
    "y",
    "radius",
    "vx",
    "vy",
    "omega",
    "contact_normal_force",
    "contact_tangential_force",
)


def final_overlaps(final: dict) -> dict:
    """Largest overlap / smaller radius of a final state, recomputed from its positions:
    grain-grain and grain-membrane pairs (membrane-membrane pairs are bonded, not contacts),
    and every particle against every active wall; plus the grains outside the specimen
    (beyond a wall line, or with membranes outside the chains' x at their height)."""
    x = np.asarray(final["x"], float)
    y = np.asarray(final["y"], float)
    r = np.asarray(final["radius"], float)
    kind = np.asarray(final.get("kind", np.zeros(x.size)), int)
    attrs = final.get("attrs", {})
    walls = attrs.get("walls") or [math.nan] * 4
    active = attrs.get("walls_active") or [1, 1, 1, 1]
    worst = 0.0
    n = x.size
    for i in range(n):
        dx = x[i] - x[i + 1 :]
        dy = y[i] - y[i + 1 :]
        dist = np.hypot(dx, dy)
        h = r[i] + r[i + 1 :] - dist
        pair = (kind[i] == 0) | (kind[i + 1 :] == 0)
        if np.any(pair & (h > 0)):
            ratio = h[pair] / np.minimum(r[i], r[i + 1 :][pair])
            worst = max(worst, float(np.max(ratio)))
    normal = ((1, 0), (-1, 0), (0, 1), (0, -1))
    for w in range(4):
        if not active[w] or not np.isfinite(walls[w]):
            continue
        nx, ny = normal[w]
        gap = (x - walls[w]) * nx + (y - walls[w]) * ny
        worst = max(worst, float(np.max((r - gap) / r)))
    escaped = 0
    grains = kind == 0
    chains = attrs.get("membrane_chains") or []
    if len(chains) == 2:
        (a0, b0), (a1, b1) = chains
        left_y, left_x = y[a0 : b0 + 1], x[a0 : b0 + 1]
        right_y, right_x = y[a1 : b1 + 1], x[a1 : b1 + 1]
        lo = np.interp(y[grains], left_y[np.argsort(left_y)], left_x[np.argsort(left_y)])
        hi = np.interp(y[grains], right_y[np.argsort(right_y)], right_x[np.argsort(right_y)])
        escaped += int(np.sum((x[grains] < lo) | (x[grains] > hi)))
    for w in range(4):
        if active[w] and np.isfinite(walls[w]):
            nx, ny = normal[w]
            gap = (x[grains] - walls[w]) * nx + (y[grains] - walls[w]) * ny
            escaped += int(np.sum(gap < 0))
    return {"final_max_overlap_ratio": worst, "escaped": escaped}


def _float(v) -> float:
    return math.nan if v is None else float(v)


def inspect_store(path: str) -> dict:
    """What a run store holds: status, stop reason, and the garbage checks (finite series,
    series max_overlap_ratio against the guard bound, finite final arrays, recomputed final
    overlaps, grains out of the specimen)."""
    from pipeline.stores import read_attrs, read_group, read_series

    attrs = read_attrs(path)
    bound = float(attrs["scene"]["guards"]["max_overlap_fraction"])
    series = read_series(path)
    problems = []
    for col in CORE_SERIES:
        if col in series and not np.all(np.isfinite(series[col].to_numpy(float))):
            problems.append(f"series {col} not finite")
    has_membranes = any(st.get("membranes") for st in attrs["scene"]["stages"])
    for side in SIDES:
        for what in ("position", "displacement", "force"):
            col = f"wall_{side}_{what}"
            if col not in series:
                continue
            v = series[col].to_numpy(float)
            if np.any(np.isinf(v)):
                problems.append(f"series {col} infinite")
            if np.any(np.isnan(v)) and not (has_membranes and side in ("left", "right")):
                problems.append(f"series {col} NaN")
    for col in series.columns:
        if np.any(np.isinf(series[col].to_numpy(float))):
            problems.append(f"series {col} infinite")
    series_overlap = float(series["max_overlap_ratio"].max()) if len(series) else math.nan
    if series_overlap > bound:
        problems.append(f"series max_overlap_ratio {series_overlap:.3g} > guard bound {bound}")
    final = read_group(path, "final")
    final_finite = all(
        np.all(np.isfinite(np.asarray(final[a], float))) for a in FINAL_ARRAYS if a in final
    )
    out = {
        "status": attrs.get("status"),
        "stop_reason": attrs.get("stop_reason"),
        "guard_bound": bound,
        "series_records": int(len(series)),
        "series_max_overlap_ratio": series_overlap,
        "final_finite": bool(final_finite),
        "steps": int(attrs.get("steps") or 0),
        "wall_clock_s": _float(attrs.get("wall_clock_s")),
        "critical_time_step": float(attrs.get("critical_time_step", math.nan)),
        "energy_residual": float(series["energy_residual"].iloc[-1]) if len(series) else math.nan,
    }
    if attrs.get("status") == "completed":
        # a finished run must hold a clean final state; a guard-stopped run's final group is
        # the state that tripped the guard (documented), so only its series is judged
        if not final_finite:
            problems.append("final arrays not finite")
        else:
            geo = final_overlaps(final)
            out.update(geo)
            if geo["final_max_overlap_ratio"] > bound:
                problems.append(
                    f"final overlap {geo['final_max_overlap_ratio']:.3g} > guard bound {bound}"
                )
            if geo["escaped"]:
                problems.append(f"{geo['escaped']} grains outside the specimen")
    elif attrs.get("status") == "stopped":
        if not attrs.get("stop_reason"):
            problems.append("stopped without a stop_reason")
    else:
        problems.append(f"status {attrs.get('status')!r}")
    out["problems"] = problems
    return out


def classify_cell(outcome: str, inspection: dict | None, message: str | None = None) -> dict:
    """Category of one cell from how the run ended (``completed``, ``stopped`` by
    UnstableRunError, ``refused`` by SceneError, ``error``: any other exception) and the
    store inspection: ``stable`` (completed, nothing wrong), ``guard`` (a guard stopped it
    and its series are clean), ``refused``, ``blown_up`` (garbage in the store without a
    guard stop, or a guard stop whose series already held garbage), ``error``."""
    problems = list((inspection or {}).get("problems", []))
    reason = (inspection or {}).get("stop_reason") or message
    if outcome == "refused":
        return {"category": "refused", "guard": None, "message": message, "problems": problems}
    if outcome == "error":
        return {"category": "error", "guard": None, "message": message, "problems": problems}
    if problems:
        return {
            "category": "blown_up",
            "guard": guard_kind(reason),
            "message": reason,
            "problems": problems,
        }
    if outcome == "stopped":
        return {
            "category": "guard",
            "guard": guard_kind(reason),
            "message": reason,
            "problems": problems,
        }
    return {"category": "stable", "guard": None, "message": None, "problems": problems}


def run_cell(scene: dict, store: str) -> dict:
    """Run one stability cell into ``store`` and classify it (``classify_cell``)."""
    from solver import SceneError, UnstableRunError, run_scene

    if os.path.exists(store):
        shutil.rmtree(store)
    outcome, message = "completed", None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            run_scene(scene, store, resume=False, progress="none")
        except UnstableRunError as exc:
            outcome, message = "stopped", str(exc)
        except SceneError as exc:
            outcome, message = "refused", str(exc)
        except Exception as exc:  # noqa: BLE001 - any other failure is a finding
            outcome, message = "error", f"{type(exc).__name__}: {exc}"
    inspection = inspect_store(store) if os.path.exists(store) else None
    cell = classify_cell(outcome, inspection, message)
    cell["inspection"] = inspection
    return cell


def run_case(config: dict, case_name: str, out_dir: str) -> pd.DataFrame:
    """Every cell (integrator x dt/dt_c) of one stability case; one store per cell in
    ``out_dir``. Returns the frame of cells with the single-contact theory beside them."""
    from solver.scene import load_scene

    ns = config["numerics_study"]
    st = ns["stability"]
    case = stability_cases(config)[case_name]
    specimen = stability_specimen(config, case, int(st["seed"]))
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    warm_up()
    rows = []
    for integrator in st.get("integrators", ns["integrators"]):
        theory = None
        for fraction in st["dt_fractions"]:
            scene = stability_scene(config, case_name, case, specimen, integrator, fraction)
            if theory is None:
                loaded = load_scene(scene)
                kind = np.zeros(len(specimen["radius"]), int)
                modes = contact_modes(loaded, np.asarray(specimen["radius"]), kind)
                dt_c = scene_dt_c(scene)
                strict = theory_limit(modes, integrator, dt_c)
                practical = theory_limit(
                    modes,
                    integrator,
                    dt_c,
                    growth=float(st["growth"]),
                    steps=int(st["hold_steps"]),
                )
            store = os.path.join(out_dir, f"{integrator}_dt{fraction:g}.zarr")
            cell = run_cell(scene, store)
            ins = cell.pop("inspection") or {}
            rows.append(
                {
                    "case": case_name,
                    "integrator": integrator,
                    "dt_over_dtc": float(fraction),
                    "time_step": float(scene["time_step"]),
                    "dt_c": dt_c,
                    "category": cell["category"],
                    "guard": cell["guard"],
                    "message": cell["message"],
                    "problems": "; ".join(cell["problems"]),
                    "steps": ins.get("steps"),
                    "wall_clock_s": ins.get("wall_clock_s"),
                    "series_max_overlap_ratio": ins.get("series_max_overlap_ratio"),
                    "final_max_overlap_ratio": ins.get("final_max_overlap_ratio"),
                    "energy_residual": ins.get("energy_residual"),
                    "guard_bound": ins.get("guard_bound"),
                    "store": store,
                    "theory_limit": strict["limit"],
                    "theory_practical_limit": practical["limit"],
                    "theory_mode": strict["mode"],
                    "theory_mode_practical": practical["mode"],
                }
            )
            print(
                f"{case_name} {integrator} {fraction:g}: {cell['category']} "
                f"{cell['guard'] or ''} {cell['problems'] or ''}",
                flush=True,
            )
    return pd.DataFrame(rows)


def stability_limits(cells: pd.DataFrame) -> pd.DataFrame:
    """Per case and integrator: the largest dt/dt_c that ran stable with every smaller one
    stable too, the smallest that was not, and the single-contact theory."""
    rows = []
    for (case, integ), g in cells.groupby(["case", "integrator"], sort=False):
        g = g.sort_values("dt_over_dtc")
        stable_run = math.nan
        first_bad = math.nan
        for _, row in g.iterrows():
            if row["category"] == "stable":
                stable_run = row["dt_over_dtc"]
            else:
                first_bad = row["dt_over_dtc"]
                break
        bad = g[g["category"] != "stable"]
        rows.append(
            {
                "case": case,
                "integrator": integ,
                "largest_stable": stable_run,
                "first_unstable": first_bad,
                "first_guard": (bad["guard"].iloc[0] if len(bad) else None),
                "theory_limit": float(g["theory_limit"].iloc[0]),
                "theory_practical_limit": float(g["theory_practical_limit"].iloc[0]),
                "theory_mode": g["theory_mode"].iloc[0],
                "cells": len(g),
                "stable_cells": int((g["category"] == "stable").sum()),
                "guard_cells": int((g["category"] == "guard").sum()),
                "blown_up_cells": int((g["category"] == "blown_up").sum()),
            }
        )
    return pd.DataFrame(rows)


class SilentGarbageError(AssertionError):
    """A stability cell ended with garbage in its store and no guard stop (a solver bug)."""


def check_map(cells: pd.DataFrame) -> dict:
    """The no-silent-garbage check over a map: every store is re-inspected; a cell fails if
    it is ``blown_up`` or ``error``, or if its store shows problems now. Returns a summary
    dict (``ok``, counts, failures with their reproducer scene paths)."""
    failures = []
    for _, row in cells.iterrows():
        ins = inspect_store(row["store"]) if os.path.exists(row["store"]) else None
        problems = list(ins["problems"]) if ins else ["store missing"]
        if row["category"] in ("blown_up", "error") or problems:
            failures.append(
                {
                    "case": row["case"],
                    "integrator": row["integrator"],
                    "dt_over_dtc": float(row["dt_over_dtc"]),
                    "category": row["category"],
                    "message": row.get("message"),
                    "problems": problems,
                    "store": row["store"],
                }
            )
    counts = cells["category"].value_counts().to_dict()
    return {
        "ok": not failures,
        "cells": int(len(cells)),
        "counts": {k: int(v) for k, v in counts.items()},
        "failures": failures,
    }


def assert_no_silent_garbage(summary: dict) -> None:
    """Raise SilentGarbageError naming every failing cell of a ``check_map`` summary."""
    if summary["ok"]:
        return
    lines = [
        f"{f['case']} {f['integrator']} dt = {f['dt_over_dtc']:g} dt_c: {f['category']}: "
        f"{'; '.join(f['problems']) or f['message']} (store {f['store']})"
        for f in summary["failures"]
    ]
    raise SilentGarbageError(
        "cells that ended with garbage and no guard stop (solver bugs; the scene is in each "
        "store's attrs):\n  " + "\n  ".join(lines)
    )


def write_json(data, path: str) -> None:
    """Write ``data`` as indented JSON (NaN -> null)."""

    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, (float, np.floating)):
            return float(v) if np.isfinite(v) else None
        if isinstance(v, np.integer):
            return int(v)
        if isinstance(v, np.bool_):
            return bool(v)
        return v

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(clean(data), indent=2) + "\n")


# --------------------------------------------------------------------------------------------
# the rules' outputs


def _study_time_scales(config: dict) -> dict:
    """dt_c of the study's smallest grain and of its membrane chain: the numbers a time step
    chosen from the recommendation must respect."""
    mat = config["material"]
    grading = config["specimen"].get("grading") or {}
    r_min = float(grading.get("radius_range", [5e-4])[0])
    t = float(mat["thickness"])
    m_min = float(mat["density"]) * math.pi * r_min**2 * t
    mem = config["membrane"]
    m_m = float(mem["density"]) * math.pi * float(mem["radius"]) ** 2 * t
    return {
        "dt_c_grains": 2.0 * math.sqrt(m_min / float(mat["normal_stiffness"])),
        "dt_c_membrane_chain": 2.0 * math.sqrt(m_m / (4.0 * float(mem["bond_stiffness"]))),
    }


def write_accuracy(
    config: dict, inputs: dict, outputs: dict, dpi: int = 150, servo_times: dict | None = None
) -> dict:
    """Rule ``accuracy``: the tidy work-precision table, the runs table and the
    recommendation (YAML), from the micro table and the run tables of the sweep, reference
    and spread jobs; ``servo_times`` (name: s) go into the notes. Returns the
    recommendation. The figure is drawn from these files by rule ``accuracy_figure``."""
    import yaml

    micro = pd.read_csv(inputs["micro"])
    frames = [pd.read_csv(inputs["reference"])]
    for key in ("sweeps", "spread"):
        paths = inputs[key]
        paths = [paths] if isinstance(paths, str) else list(paths)
        frames += [pd.read_csv(p) for p in paths]
    runs = pd.concat(frames, ignore_index=True)
    macro, bands = macro_table(config, runs)
    table = work_precision_table(micro, macro)
    Path(outputs["table"]).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(outputs["table"], index=False)
    runs.to_csv(outputs["runs"], index=False)
    rec = recommend(table, config, bands)
    scales = _study_time_scales(config)
    rec["study_time_scales"] = scales
    servo_note = "A force-controlled wall's servo relaxes over servo_time: keep dt well below it."
    if servo_times:
        rec_dt = (rec.get("recommended") or {}).get("time_step")
        parts = ", ".join(f"{k} {v:.1e} s" for k, v in servo_times.items())
        servo_note = f"Servo times in the config: {parts}; keep dt well below them"
        if rec_dt:
            worst = min(servo_times.values())
            servo_note += f" (the recommended dt is {rec_dt / worst:.2g} of the shortest)"
        servo_note += "."
    notes = [
        "From a scenario-1 compaction of {n} disks at {v} m/s (docs/numerics.md); dt/dt_c "
        "carries over to the full specimen (same smallest grain).".format(
            n=config["numerics_study"]["accuracy"]["macro"]["n"],
            v=config["numerics_study"]["accuracy"]["macro"]["speed"],
        ),
        "Scenes with membranes have dt_c = {:.3e} s (membrane chain), not {:.3e} s: the same "
        "dt is a larger fraction of it (see the stability map).".format(
            scales["dt_c_membrane_chain"], scales["dt_c_grains"]
        ),
        servo_note,
    ]
    rec["notes"] = notes
    with open(outputs["recommendation"], "w") as fh:
        yaml.safe_dump(_plain(rec), fh, sort_keys=False)
    print(yaml.safe_dump(_plain(rec), sort_keys=False), flush=True)
    return rec


def _plain(v):
    """numpy scalars and NaN -> plain Python (YAML/JSON-safe)."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    return v


def write_stability(cell_tables: list[str], outputs: dict, dpi: int = 150) -> dict:
    """Rule ``stability``: the map and limits tables and the no-silent-garbage check
    (written to ``outputs['check']``, then raised as SilentGarbageError if it fails); rule
    ``stability_figure`` draws the figure from the tables."""
    cells = pd.concat([pd.read_csv(p) for p in cell_tables], ignore_index=True)
    limits = stability_limits(cells)
    Path(outputs["map"]).parent.mkdir(parents=True, exist_ok=True)
    cells.to_csv(outputs["map"], index=False)
    limits.to_csv(outputs["limits"], index=False)
    summary = check_map(cells)
    write_json(summary, outputs["check"])
    print(limits.to_string(), flush=True)
    print(json.dumps(_plain(summary), indent=2), flush=True)
    assert_no_silent_garbage(summary)
    return summary
