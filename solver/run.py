"""Running a scene: assembly of the state, stages, stop conditions, guards, records,
checkpoints and resume. The numerical work is in ``solver.kernels``; this module only
orchestrates it.
"""

import math
import os
import shutil
import subprocess
import sys
import time as wallclock
import warnings

import numba
import numpy as np

from . import growth as radius_growth
from .kernels import diagnostics
from .kernels.neighbours import (
    build_neighbour_list,
    build_wall_candidates,
    carry_pair_values,
    row_reach,
)
from .kernels.state import (
    DONE,
    FIXED,
    FORCE,
    GEAR5,
    NONFINITE,
    OVERLAP,
    PRESSURE,
    REBUILD,
    VELOCITY,
    VERLET,
    Control,
    Material,
    Membranes,
    Neighbours,
    Particles,
    Walls,
)
from .kernels.step import advance, advance_threads, evaluate_forces
from .kernels.walls import loaded_length, pressure_walls_kinetic_energy, pressure_walls_start
from .lock import store_lock
from .outputs import check_out_path, existing_run, same_scene
from .scene import load_scene, membrane_properties
from .spectrum import auto_time_step, simulation_spectrum, single_contact_modes
from .store import RunStore
from .validation import prepare_scene
from .version import __version__

SIDES = ("left", "right", "bottom", "top")
MODES = {"fixed": FIXED, "velocity": VELOCITY, "force": FORCE, "pressure": PRESSURE}
INWARD = np.array([1.0, -1.0, 1.0, -1.0])
# the pressure walls' state (absent from checkpoints written before them)
NEW_WALL_FIELDS = ("mass", "damping", "rigid_velocity", "rigid_acceleration")


class UnstableRunError(RuntimeError):
    """A guard stopped the run; the message says where, when and why."""


class StageBoundError(UnstableRunError):
    """A stage reached its step bound (stop.max_steps) before its stop condition."""


def _versions():
    import numba
    import zarr

    return {
        "biaxdem": __version__,
        "numba": numba.__version__,
        "numpy": np.__version__,
        "zarr": zarr.__version__,
    }


def _git_commit():
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


class Simulation:
    """The state of one scene in memory, advanced stage by stage.

    Build it with ``Simulation(scene)`` (validated dict or path), run it with ``run()``.
    Without a store it runs in memory only (tests, benchmarks).
    """

    def __init__(self, scene, store=None):
        # every check of `python -m solver validate`, before anything is built
        prepared = prepare_scene(scene)
        self.scene = prepared.scene
        self.store = store
        sc = self.scene
        data = prepared.particles
        mat = sc["material"]
        self.density = mat["density"]
        self.thickness = mat["thickness"]
        kind = data["kind"]
        # time_step: auto sets dt from the packing's highest mode (solver/spectrum.py)
        self.auto_time_step = sc["time_step"] == "auto"
        self.dt = math.nan if self.auto_time_step else float(sc["time_step"])
        self.dt_c, self.dt_c_reason = prepared.dt_c, prepared.dt_c_reason
        self.grain_radius_min = float(data["radius"][kind == 0].min())
        self.membrane = prepared.membrane
        self.skin = float(sc.get("neighbour", {}).get("skin", 0.2 * self.grain_radius_min))
        friction = mat["friction"]
        mem = self.membrane or {}
        self.material = Material(
            float(mat["normal_stiffness"]),
            float(mat["tangential_stiffness"]),
            float(mat["normal_damping"]),
            float(mat["tangential_damping"]),
            float(friction["particle_particle"]),
            float(friction["particle_membrane"]),
            float(friction["particle_wall"]),
            1.0 if mat["clip_normal_force"] else 0.0,
            float(sc["gravity"][0]),
            float(sc["gravity"][1]),
            float(self.thickness),
            float(mem.get("bond_stiffness", 0.0)),
            float(mem.get("bond_damping", 0.0)),
            float(mem.get("radius", 0.0)),
        )
        self.integrator = GEAR5 if sc["integrator"]["name"] == "gear5" else VERLET
        self.has_friction = any(v > 0 for v in friction.values())
        # the work is cut into chunks by this number, whatever the cores: results depend on
        # it alone, not on how many threads numba can start here
        self.threads = int(sc["threads"])
        self.has_gravity = any(g != 0.0 for g in sc["gravity"])
        self._set_particles(
            data["x"], data["y"], data["radius"], data["vx"], data["vy"], data["omega"], kind
        )
        box = sc["box"]
        origin = np.array([box["left"], box["right"], box["bottom"], box["top"]], float)
        self.walls = Walls(
            position=origin.copy(),
            origin=origin.copy(),
            inward_velocity=np.zeros(4),
            mode=np.zeros(4, np.int64),
            active=np.ones(4, np.int64),
            speed=np.zeros(4),
            max_displacement=np.full(4, 10.0),
            speed_ramp_time=np.zeros(4),
            servo_time=np.full(4, 2e-4),
            servo_max_speed=np.full(4, 0.05),
            servo_integral_time=np.zeros(4),
            servo_integral=np.zeros(4),
            force=np.zeros(4),
            membrane_force=np.zeros(4),
            tangential_force=np.zeros(4),
            contacts=np.zeros(4, np.int64),
            target_force=np.zeros(4),
            mass=np.zeros(4),
            damping=np.zeros(4),
            rigid_velocity=np.zeros(4),
            rigid_acceleration=np.zeros(4),
            spring=np.zeros((self.n, 4)),
            normal_force_pair=np.zeros((self.n, 4)),
            tangential_force_pair=np.zeros((self.n, 4)),
        )
        self.chains = list(data.get("membrane_chains") or [])
        self.rest_length = data.get("rest_length")
        if self.chains:
            self.walls.active[0] = 0
            self.walls.active[1] = 0
        self._set_membranes()
        self.accumulators = np.zeros(3)
        self.status = np.zeros(4, np.int64)
        self.step = 0
        self.stage_index = 0
        self.stage_start_step = 0
        self.stage_start_time = 0.0
        self.stage_ke_peak = 0.0
        self.stage_height0 = origin[3] - origin[2]
        self.stage_log = []
        self.snapshots_done = []
        self.neighbours = None
        self.energy0 = None
        self.wall_seconds = 0.0
        self.stop_reason = None
        self.growth_done = False  # a growth stage's target reached (solver/growth.py)
        self.radius_max_build = 0.0
        self._pressure_table = (np.zeros(1), np.zeros(1))
        # energies below this are round-off for the guard: a millionth of the energy of a
        # contact compressed by the smallest radius
        self.energy_floor = 1e-6 * self.material.normal_stiffness * self.grain_radius_min**2
        if self.auto_time_step:  # until the first state is built: the single contacts'
            self._auto_records = 0
            self.dt = self._auto_dt(packing=False)

    # -- assembly ---------------------------------------------------------------------
    def _set_particles(self, x, y, radius, vx, vy, omega, kind, angle=None):
        n = x.shape[0]
        self.n = n
        mass = self.density * math.pi * radius**2 * self.thickness
        if self.membrane is not None and np.any(kind == 1):
            mass = np.where(
                kind == 1, self.membrane["density"] * math.pi * radius**2 * self.thickness, mass
            )
        position = np.zeros((n, 3))
        position[:, 0] = x
        position[:, 1] = y
        if angle is not None:
            position[:, 2] = angle
        velocity = np.zeros((n, 3))
        velocity[:, 0] = vx
        velocity[:, 1] = vy
        velocity[:, 2] = omega
        gear_n = n if self.integrator == GEAR5 else 0
        inertia = 0.5 * mass * radius**2
        inverse_mass = np.stack([1.0 / mass, 1.0 / mass, 1.0 / inertia], axis=1)
        self.particles = Particles(
            position=position,
            velocity=velocity,
            acceleration=np.zeros((n, 3)),
            gear=np.zeros((6, gear_n, 3)),
            step_velocity=np.zeros((n, 3)),
            eval_velocity=velocity.copy(),
            force=np.zeros((n, 3)),
            applied_force=np.zeros((n, 2)),
            radius=np.ascontiguousarray(radius),
            mass=mass,
            inertia=inertia,
            inverse_mass=np.ascontiguousarray(inverse_mass),
            kind=np.ascontiguousarray(kind, dtype=np.int64),
            reference_position=position[:, :2].copy(),
        )

    def _set_membranes(self):
        chains = self.chains
        if chains:
            bond_i = np.concatenate([np.arange(a, b) for a, b in chains]).astype(np.int64)
            bond_j = bond_i + 1
            if self.rest_length is None:
                pos = self.particles.position
                self.rest_length = np.hypot(
                    pos[bond_j, 0] - pos[bond_i, 0], pos[bond_j, 1] - pos[bond_i, 1]
                )
            first = np.array([a for a, _ in chains], np.int64)
            last = np.array([b for _, b in chains], np.int64)
            orientation = np.array([-1.0, 1.0][: len(chains)])
        else:
            bond_i = bond_j = np.zeros(0, np.int64)
            self.rest_length = np.zeros(0)
            first = last = np.zeros(0, np.int64)
            orientation = np.zeros(0)
        self.membranes = Membranes(
            bond_i,
            bond_j,
            np.asarray(self.rest_length, float),
            first,
            last,
            orientation,
            np.zeros((len(chains), 2)),
            # the ends' vertical velocities as they are: no inertia force at the start
            np.array(
                [[self.particles.velocity[a, 1], self.particles.velocity[b, 1]] for a, b in chains]
            ).reshape(len(chains), 2),
        )

    def _control(self, stage_start_time=None):
        alpha0 = float(self.scene["integrator"]["alpha0"])
        table_t, table_v = self._pressure_table
        return Control(
            self.dt,
            self.integrator,
            alpha0,
            self.skin,
            float(self.scene["guards"]["max_overlap_fraction"]),
            self.has_gravity,
            bool(self.chains),
            self.has_friction,
            bool(np.any((self.walls.mode == PRESSURE) & (self.walls.active == 1))),
            self.threads,
            self.stage_start_time if stage_start_time is None else stage_start_time,
            table_t,
            table_v,
        )

    def _rebuild(self):
        p = self.particles
        if self.neighbours is None:
            old = (np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0))
        else:
            old_start = self.neighbours.start
            if old_start.shape[0] < self.n + 1:  # particles were appended (membranes)
                old_start = np.concatenate(
                    [old_start, np.full(self.n + 1 - old_start.shape[0], old_start[-1])]
                )
            old = (old_start, self.neighbours.neighbour, self.neighbours.spring)
        skin = radius_growth.build_skin(self)
        start, neighbour, spring = build_neighbour_list(
            p.position[:, :2], p.radius, p.kind, skin, *old
        )
        candidates, candidate_start = build_wall_candidates(
            p.position[:, :2], p.radius, self.walls.position, self.walls.active, skin
        )
        self.radius_max_build = float(p.radius.max())
        # the last forces travel with their pairs: the tangential one enters the next step's
        # dissipation, the normal one the records
        if self.neighbours is not None:
            forces = carry_pair_values(
                old[0],
                old[1],
                np.stack([self.neighbours.normal_force, self.neighbours.tangential_force], axis=1),
                start,
                neighbour,
            )
        else:
            forces = np.zeros((neighbour.shape[0], 2))
        self.neighbours = Neighbours(
            start,
            neighbour,
            spring,
            np.ascontiguousarray(forces[:, 0]),
            np.ascontiguousarray(forces[:, 1]),
            np.ones(self.n, dtype=np.uint8),  # carried history: every row may have some
            np.array([row_reach(start, neighbour)], dtype=np.int64),
            candidates,
            candidate_start,
            self.walls.position.copy(),
        )
        p.reference_position[:, :] = p.position[:, :2]
        self.rebuilds = getattr(self, "rebuilds", 0) + 1

    def _initialise_integrator(self, new_only=None):
        """Forces at the current state; Verlet accelerations and Gear derivatives from them."""
        p = self.particles
        p.eval_velocity[:, :] = p.velocity
        pressure = self._pressure_now()
        evaluate_forces(
            p,
            self.neighbours,
            self.walls,
            self.membranes,
            self.material,
            self._control(),
            pressure,
            np.zeros_like(p.velocity),
        )
        accel = p.force.copy()
        accel[:, 0] /= p.mass
        accel[:, 1] /= p.mass
        accel[:, 2] /= p.inertia
        p.acceleration[:, :] = accel
        if self.integrator == GEAR5:
            rows = slice(None) if new_only is None else new_only
            g = p.gear
            g[0, rows] = p.position[rows]
            g[1, rows] = p.velocity[rows] * self.dt
            g[2, rows] = accel[rows] * 0.5 * self.dt**2
            g[3:, rows] = 0.0
        pressure_walls_start(self.walls, p, self.membranes, pressure, self.material.membrane_radius)

    # -- time_step: auto ---------------------------------------------------------------
    AUTO_TIME_STEP = {"safety": 0.5, "every_records": 10, "estimate": "eigenvalue"}

    def _auto_settings(self):
        return {**self.AUTO_TIME_STEP, **self.scene.get("auto_time_step", {})}

    def _auto_dt(self, packing=True):
        """safety x the smallest stable dt of the packing's highest mode and the stiffest
        single contacts (solver.spectrum.auto_time_step), s."""
        opts = self._auto_settings()
        p = self.particles
        membrane_mass = None
        if self.membrane is not None:
            r_m = self.membrane["radius"]
            membrane_mass = self.membrane["density"] * math.pi * r_m**2 * self.thickness
        modes = single_contact_modes(p.mass[p.kind == 0], self.material, membrane_mass)
        spectra = None
        if packing:
            eigen = opts["estimate"] == "eigenvalue"
            # every spring, and the normal springs alone (solver.spectrum.packing_time_step)
            spectra = (simulation_spectrum(self, eigen), simulation_spectrum(self, eigen, False))
        name = "gear5" if self.integrator == GEAR5 else "verlet"
        alpha0 = float(self.scene["integrator"]["alpha0"])
        return auto_time_step(spectra, modes, name, alpha0, opts["safety"], opts["estimate"])

    def _update_time_step(self):
        """Re-estimate dt of time_step: auto; Gear's scaled derivatives follow it."""
        new = self._auto_dt()
        if new != self.dt:
            if self.integrator == GEAR5:
                for k in range(1, 6):
                    self.particles.gear[k] *= (new / self.dt) ** k
            self.dt = new

    def _pressure_now(self):
        from .kernels.walls import table_value

        t, v = self._pressure_table
        return table_value(self.accumulators[2] - self.stage_start_time, t, v)

    # -- stages -----------------------------------------------------------------------
    def _begin_stage(self, index, fresh=True):
        stage = self.scene["stages"][index]
        self.stage_index = index
        table = stage["pressure"]
        self._pressure_table = (np.asarray(table["time"], float), np.asarray(table["value"], float))
        if fresh:
            self.stage_start_step = self.step
            self.stage_start_time = float(self.accumulators[2])
            self.stage_ke_peak = 0.0
            self.stage_height0 = float(self.walls.position[3] - self.walls.position[2])
            self.growth_done = False
        joined = []  # walls that become pressure walls with this stage
        for side, wall in stage.get("walls", {}).items():
            k = SIDES.index(side)
            if fresh and wall["mode"] == "pressure" and self.walls.mode[k] != PRESSURE:
                joined.append((k, wall))
            self.walls.mode[k] = MODES[wall["mode"]]
            self.walls.speed[k] = wall["velocity"]
            self.walls.max_displacement[k] = wall["max_displacement"]
            self.walls.speed_ramp_time[k] = wall.get("ramp_time", 0.0)
            self.walls.servo_time[k] = wall["servo_time"]
            self.walls.servo_max_speed[k] = wall["servo_max_speed"]
            self.walls.servo_integral_time[k] = wall.get(
                "servo_integral_time", 20.0 * wall["servo_time"]
            )
            if fresh:
                self.walls.servo_integral[k] = 0.0
        if stage["membranes"] and not self.chains and fresh:
            self._insert_membranes()
        if joined:
            self._start_pressure_walls(joined)

    def _start_pressure_walls(self, joined):
        """Mass, damping and initial state of the walls that become rigid bodies under
        pressure (STUDY section 8): they keep the speed they had; default mass = the
        membrane chain's mass per length times the length the wall loads now."""
        w = self.walls
        mem = self.membrane or membrane_properties(
            self.scene, self.particles.radius[self.particles.kind == 0]
        )
        per_length = mem["density"] * math.pi * mem["radius"] ** 2 * self.thickness
        per_length /= mem["spacing"]
        for k, wall in joined:
            length = loaded_length(
                w, self.particles, self.membranes, k, self.material.membrane_radius
            )
            w.mass[k] = wall["mass"] if "mass" in wall else per_length * length
            w.damping[k] = wall.get("damping", 0.0)
            w.rigid_velocity[k] = w.inward_velocity[k]
        pressure_walls_start(
            w, self.particles, self.membranes, self._pressure_now(), self.material.membrane_radius
        )

    def _insert_membranes(self):
        """Replace the left and right walls by particle chains where the walls stand."""
        mem = self.membrane
        r_m = mem["radius"]
        w = self.walls.position
        height = (w[3] - r_m) - (w[2] + r_m)
        count = int(math.ceil(height / mem["spacing"])) + 1
        ys = np.linspace(w[2] + r_m, w[3] - r_m, count)
        p = self.particles
        grains = self.n
        xs = np.concatenate([np.full(count, w[0] - r_m), np.full(count, w[1] + r_m)])
        x = np.concatenate([p.position[:, 0], xs])
        y = np.concatenate([p.position[:, 1], ys, ys])
        radius = np.concatenate([p.radius, np.full(2 * count, r_m)])
        kind = np.concatenate([p.kind, np.ones(2 * count, np.int64)])
        vel = np.concatenate([p.velocity, np.zeros((2 * count, 3))])
        old = p
        self._set_particles(
            x,
            y,
            radius,
            vel[:, 0],
            vel[:, 1],
            vel[:, 2],
            kind,
            angle=np.concatenate([old.position[:, 2], np.zeros(2 * count)]),
        )
        p = self.particles
        p.acceleration[:grains] = old.acceleration
        if self.integrator == GEAR5:
            p.gear[:, :grains] = old.gear
        p.applied_force[:grains] = old.applied_force
        self.chains = [(grains, grains + count - 1), (grains + count, grains + 2 * count - 1)]
        self.rest_length = None
        self._set_membranes()
        walls = self.walls
        pad = np.zeros((2 * count, 4))
        self.walls = walls._replace(
            spring=np.concatenate([walls.spring, pad]),
            normal_force_pair=np.concatenate([walls.normal_force_pair, pad]),
            tangential_force_pair=np.concatenate([walls.tangential_force_pair, pad]),
        )
        self.walls.active[0] = 0
        self.walls.active[1] = 0
        self._rebuild()
        self._initialise_integrator(new_only=slice(grains, None))

    def displacement(self, side):
        k = SIDES.index(side)
        return float(INWARD[k] * (self.walls.position[k] - self.walls.origin[k]))

    def _steps_to_event(self):
        """Steps until the next exactly schedulable event (stop or snapshot), or None."""
        stage = self.scene["stages"][self.stage_index]
        stop = stage["stop"]
        candidates = []
        t = self.accumulators[2]
        if "time" in stop:
            candidates.append((self.stage_start_time + stop["time"] - t) / self.dt)
        if "max_time" in stop:
            candidates.append((self.stage_start_time + stop["max_time"] - t) / self.dt)
        if "max_steps" in stop:
            candidates.append(self.stage_start_step + stop["max_steps"] - self.step)
        for ts in self.scene["record"]["snapshot_times"]:
            if ts > t and ("time", ts) not in self.snapshots_done:
                candidates.append((ts - t) / self.dt)
        if "displacement" in stop:
            k = SIDES.index(stop["wall"])
            if self.walls.mode[k] == VELOCITY and self.walls.speed[k] > 0:
                togo = stop["displacement"] - self.displacement(stop["wall"])
                candidates.append(togo / (self.walls.speed[k] * self.dt))
        k = SIDES.index(stop.get("wall", "bottom"))
        if self.walls.mode[k] == VELOCITY and self.walls.speed[k] > 0:
            for u in self.scene["record"]["snapshot_displacements"]:
                if ("displacement", u) not in self.snapshots_done:
                    togo = u - self.displacement(SIDES[k])
                    if togo > 0:
                        candidates.append(togo / (self.walls.speed[k] * self.dt))
        candidates = [c for c in candidates if c > 1e-9]
        if not candidates:
            return None
        return max(1, int(math.ceil(min(candidates) - 1e-6)))

    def _steps_to_displacement_mark(self):
        """Steps until the stop wall (or the bottom one) of a velocity stage has moved to the
        next multiple of ``record.every_displacement``, or None: every wall speed then gets
        its F(u) at the same resolution in u."""
        du = self.scene["record"].get("every_displacement")
        if du is None:
            return None
        side = self.scene["stages"][self.stage_index]["stop"].get("wall", "bottom")
        k = SIDES.index(side)
        w = self.walls
        if not w.active[k] or w.mode[k] != VELOCITY or w.speed[k] <= 0.0:
            return None
        moved = self.displacement(side)
        if moved >= w.max_displacement[k] - 1e-12:
            return None
        target = (math.floor(moved / du + 1e-6) + 1.0) * du
        return max(1, int(math.ceil((target - moved) / (w.speed[k] * self.dt) - 1e-6)))

    def stage_progress(self):
        """How far the current stage is towards its stop condition, 0..1, or None."""
        stop = self.scene["stages"][self.stage_index]["stop"]
        stage_time = self.accumulators[2] - self.stage_start_time
        parts = []
        if "displacement" in stop and stop["displacement"] > 0:
            parts.append(self.displacement(stop["wall"]) / stop["displacement"])
        for key in ("time", "max_time"):
            if key in stop:
                parts.append(stage_time / stop[key])
        if "max_steps" in stop:  # the bound: a stop that is never met still ends
            parts.append((self.step - self.stage_start_step) / stop["max_steps"])
        if "axial_strain" in stop:
            height = self.walls.position[3] - self.walls.position[2]
            parts.append((self.stage_height0 - height) / self.stage_height0 / stop["axial_strain"])
        if not parts:
            return None
        return min(max(max(parts), 0.0), 1.0)

    def _stage_finished(self, record):
        stage = self.scene["stages"][self.stage_index]
        stop = stage["stop"]
        stage_time = self.accumulators[2] - self.stage_start_time
        eps = 0.5 * self.dt
        if "max_time" in stop and stage_time >= stop["max_time"] - eps:
            return "max_time"
        if "time" in stop and stage_time >= stop["time"] - eps:
            return "time"
        if "displacement" in stop:
            if self.displacement(stop["wall"]) >= stop["displacement"] - 1e-12:
                return "displacement"
        if "axial_strain" in stop:
            height = self.walls.position[3] - self.walls.position[2]
            if (self.stage_height0 - height) / self.stage_height0 >= stop["axial_strain"]:
                return "axial_strain"
        if "area_fraction" in stop and (
            self.growth_done or record["area_fraction"] >= stop["area_fraction"]
        ):
            return "area_fraction"
        if "mean_wall_stress" in stop:
            if radius_growth.mean_wall_stress(self) >= stop["mean_wall_stress"]:
                return "mean_wall_stress"
        if "kinetic_energy_fraction" in stop and stage_time >= stop.get("min_time", 0.0) - eps:
            ke = record["kinetic_relative"]
            peak = self.stage_ke_peak
            if (
                peak > 0
                and ke <= stop["kinetic_energy_fraction"] * peak
                and self._servos_settled(stop.get("force_tolerance", 0.01))
            ):
                return "kinetic_energy"
        if "kinetic_energy_threshold" in stop and stage_time >= stop.get("min_time", 0.0) - eps:
            # for a stage that starts at rest, where a fraction of the peak means little
            ke = record["kinetic_relative"]
            tolerance = stop.get("force_tolerance", 0.01)
            if ke <= stop["kinetic_energy_threshold"] and self._servos_settled(tolerance):
                return "kinetic_energy"
        if "max_steps" in stop and self.step - self.stage_start_step >= stop["max_steps"]:
            return "max_steps"
        return None

    def _stop_at_bound(self, reason):
        """A stage that ended on its step bound stops the run (StageBoundError)."""
        if reason != "max_steps":
            return
        stage = self.scene["stages"][self.stage_index]
        stop = stage["stop"]
        goal = ", ".join(f"{k} = {v}" for k, v in stop.items() if k != "max_steps")
        msg = (
            f"stopped at step {self.step} (t = {self.accumulators[2]:.6e} s): stage "
            f"{self.stage_index} '{stage['name']}' reached its bound of {stop['max_steps']} "
            f"steps (scene field 'stages.{self.stage_index}.stop.max_steps') before its stop "
            f"condition ({goal}); bottom wall moved {self.displacement('bottom'):.4e} m"
        )
        self.stop_reason = msg
        raise StageBoundError(msg)

    def _servos_settled(self, tolerance):
        """True when every force-controlled wall carries its target within ``tolerance``."""
        w = self.walls
        for k in range(4):
            if w.active[k] and (w.mode[k] == FORCE or w.mode[k] == PRESSURE):
                target = w.target_force[k]
                if abs(w.force[k] - target) > tolerance * max(abs(target), 1e-12):
                    return False
        return True

    # -- records ----------------------------------------------------------------------
    def measure(self):
        """One record of the time series (dict of floats, SI)."""
        p = self.particles
        w = self.walls
        et, er, e_relative, e_total = diagnostics.kinetic_energy(p)
        e_el = diagnostics.elastic_energy(p, self.neighbours, w, self.membranes, self.material)
        z, z_kept, rattlers, f_max, overlap = diagnostics.contact_statistics(p, self.neighbours, w)
        r_m = self.material.membrane_radius
        area = diagnostics.enclosed_area(p, self.membranes, w, r_m)
        grains = p.kind == 0
        grain_area = float(np.sum(math.pi * p.radius[grains] ** 2))
        work, lost, t = self.accumulators
        energy = e_total + e_el + pressure_walls_kinetic_energy(w)
        if self.energy0 is None:
            self.energy0 = energy
        residual_abs = work - (energy - self.energy0) - lost
        scale = max(abs(work), 1e-300)
        record = {"time": t, "step": float(self.step), "stage": float(self.stage_index)}
        for k, side in enumerate(SIDES):
            active = w.active[k] == 1
            record[f"wall_{side}_position"] = float(w.position[k]) if active else math.nan
            record[f"wall_{side}_displacement"] = self.displacement(side) if active else math.nan
            record[f"wall_{side}_force"] = float(w.force[k]) if active else math.nan
            record[f"wall_{side}_membrane_force"] = (
                float(w.membrane_force[k]) if active else math.nan
            )
            record[f"wall_{side}_target"] = (
                float(w.target_force[k])
                if active and (w.mode[k] == FORCE or w.mode[k] == PRESSURE)
                else math.nan
            )
            record[f"wall_{side}_loaded_length"] = (
                loaded_length(w, p, self.membranes, k, self.material.membrane_radius)
                if active
                else math.nan
            )
        membrane_x = {"left": math.nan, "right": math.nan}
        straightness = math.nan
        if self.chains:
            stds = []
            for (a, b), side, sign in zip(self.chains, ("left", "right"), (1.0, -1.0), strict=True):
                xs = p.position[a : b + 1, 0]
                membrane_x[side] = float(np.mean(xs) + sign * r_m)
                stds.append(float(np.std(xs)))
            straightness = float(np.mean(stds))
        record.update(
            {
                "kinetic_translational": et,
                "kinetic_relative": e_relative,
                "kinetic_rotational": er,
                "elastic_energy": e_el,
                "work_external": work,
                "dissipated": lost,
                "energy_residual": residual_abs / scale if abs(work) > 0 else residual_abs,
                "area_fraction": grain_area / area if area > 0 else math.nan,
                "enclosed_area": area,
                "coordination_number": z,
                "coordination_number_nonrattler": z_kept,
                "rattler_fraction": rattlers,
                "max_contact_force": f_max,
                "max_overlap_ratio": overlap,
                "pressure": self._pressure_now(),
                "membrane_straightness": straightness,
                "membrane_left_x": membrane_x["left"],
                "membrane_right_x": membrane_x["right"],
            }
        )
        if self.auto_time_step:
            record["time_step"] = self.dt
        self._energy_excess = (energy - self.energy0) + lost - work
        self._energy_scale = max(abs(work), self.energy0, 0.0)
        return record

    def state_arrays(self):
        """Positions, velocities and the loaded contacts: a snapshot's arrays."""
        p = self.particles
        ci, cj, fn, ft = diagnostics.contact_list(p, self.neighbours, self.walls)
        arrays = {
            "x": p.position[:, 0],
            "y": p.position[:, 1],
            "angle": p.position[:, 2],
            "radius": p.radius,
            "vx": p.velocity[:, 0],
            "vy": p.velocity[:, 1],
            "omega": p.velocity[:, 2],
            "kind": p.kind,
            "contact_i": ci,
            "contact_j": cj,
            "contact_normal_force": fn,
            "contact_tangential_force": ft,
        }
        if self.chains:
            arrays["rest_length"] = self.membranes.rest_length
        return arrays

    def state_attrs(self, label):
        return {
            "time": float(self.accumulators[2]),
            "step": int(self.step),
            "stage": self.scene["stages"][self.stage_index]["name"],
            "label": label,
            "displacement": self.displacement("bottom") if self.walls.active[2] else None,
            "walls": [float(v) for v in self.walls.position],
            "walls_active": [int(v) for v in self.walls.active],
            "membrane_chains": [list(map(int, c)) for c in self.chains],
        }

    def _snapshot_due(self):
        due = []
        t = self.accumulators[2]
        for ts in self.scene["record"]["snapshot_times"]:
            if ("time", ts) not in self.snapshots_done and t >= ts - 0.5 * self.dt:
                due.append(("time", ts))
        every = self.scene["record"].get("snapshot_interval") or 0.0
        if every > 0:  # at records only: the series and the stepping stay as without it
            mark = int(math.floor((t + 0.5 * self.dt) / every))
            if ("interval", mark) not in self.snapshots_done:
                due.append(("interval", mark))
        stop = self.scene["stages"][self.stage_index]["stop"]
        side = stop.get("wall", "bottom")
        k = SIDES.index(side)
        if self.walls.active[k]:
            for u in self.scene["record"]["snapshot_displacements"]:
                if ("displacement", u) not in self.snapshots_done:
                    if self.displacement(side) >= u - 1e-12:
                        due.append(("displacement", u))
        if "axial_strain" in stop:  # snapshots at axial strains of the stage (docs/scene.md)
            height = self.walls.position[3] - self.walls.position[2]
            strain = (self.stage_height0 - height) / self.stage_height0
            for e in self.scene["record"].get("snapshot_axial_strains", ()):
                if ("axial_strain", e) not in self.snapshots_done and strain >= e - 1e-12:
                    due.append(("axial_strain", e))
        return due

    # -- checkpoints --------------------------------------------------------------------
    _STATE = {
        "particles": Particles._fields,
        "neighbours": Neighbours._fields,
        "walls": Walls._fields,
        "membranes": Membranes._fields,
    }

    def checkpoint_state(self):
        arrays = {}
        for name, fields in self._STATE.items():
            container = getattr(self, name)
            for field in fields:
                arrays[f"{name}.{field}"] = getattr(container, field)
        arrays["accumulators"] = self.accumulators
        attrs = {
            "step": int(self.step),
            "stage_index": int(self.stage_index),
            "stage_start_step": int(self.stage_start_step),
            "stage_start_time": float(self.stage_start_time),
            "stage_ke_peak": float(self.stage_ke_peak),
            "stage_height0": float(self.stage_height0),
            "stage_log": self.stage_log,
            "snapshots_done": [list(s) for s in self.snapshots_done],
            "energy0": self.energy0,
            "chains": [list(map(int, c)) for c in self.chains],
            "series_length": self.store.series_length if self.store else 0,
            "snapshot_count": self.store.snapshot_count() if self.store else 0,
            "wall_seconds": float(self.wall_seconds),
            "rebuilds": int(getattr(self, "rebuilds", 0)),
            "growth_done": bool(self.growth_done),
            "radius_max_build": float(self.radius_max_build),
        }
        if self.auto_time_step:
            attrs.update(time_step=self.dt, auto_records=self._auto_records)
        return arrays, attrs

    def restore(self, arrays, attrs):
        def build(cls, name):
            return cls(*[field(name, f) for f in cls._fields])

        def field(name, f):
            key = f"{name}.{f}"
            if key not in arrays and name == "walls" and f in NEW_WALL_FIELDS:
                return np.zeros(4)  # a checkpoint from before pressure walls: none of them
            return np.array(arrays[key])

        self.particles = build(Particles, "particles")
        self.neighbours = build(Neighbours, "neighbours")
        self.walls = build(Walls, "walls")
        self.membranes = build(Membranes, "membranes")
        self.n = self.particles.position.shape[0]
        self.accumulators = np.array(arrays["accumulators"])
        self.step = attrs["step"]
        self.stage_start_step = attrs["stage_start_step"]
        self.stage_start_time = attrs["stage_start_time"]
        self.stage_ke_peak = attrs["stage_ke_peak"]
        self.stage_height0 = attrs["stage_height0"]
        self.stage_log = attrs["stage_log"]
        self.snapshots_done = [tuple(s) for s in attrs["snapshots_done"]]
        self.energy0 = attrs["energy0"]
        self.chains = [tuple(c) for c in attrs["chains"]]
        self.rest_length = self.membranes.rest_length
        self.wall_seconds = attrs["wall_seconds"]
        self.rebuilds = attrs.get("rebuilds", 0)
        if self.auto_time_step:
            self.dt = attrs["time_step"]
            self._auto_records = attrs["auto_records"]
        self.growth_done = attrs.get("growth_done", False)
        self.radius_max_build = attrs.get("radius_max_build", float(self.particles.radius.max()))
        self._begin_stage(attrs["stage_index"], fresh=False)

    # -- the loop -----------------------------------------------------------------------
    def advance(self, n_steps):
        """Advance ``n_steps`` steps, rebuilding the neighbour list when the kernel asks
        (and growing the radii in a growth stage: solver/growth.py)."""
        if radius_growth.stage_growth(self) is not None:
            radius_growth.advance_growing(self, n_steps, self._advance_steps)
        else:
            self._advance_steps(n_steps)

    def _advance_steps(self, n_steps):
        mid = False
        remaining = n_steps
        control = self._control()
        if self.threads > 1:  # numba's setting belongs to the calling thread
            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
        step = advance_threads if self.threads > 1 else advance
        while remaining > 0:
            worst = step(
                remaining,
                self.particles,
                self.neighbours,
                self.walls,
                self.membranes,
                self.material,
                control,
                self.accumulators,
                self.status,
                mid,
            )
            code, done = int(self.status[0]), int(self.status[1])
            self.step += done
            remaining -= done
            if code == DONE:
                return
            if code == REBUILD:
                self._rebuild()
                mid = True
                continue
            mid = False
            self._guard_stop(code, worst)

    def _guard_stop(self, code, worst):
        i = int(self.status[2])
        t = self.accumulators[2]
        where = f"at step {self.step} (t = {t:.6e} s)"
        ratio = self.dt / self.dt_c
        dt_note = (
            f"time step {self.dt:.3e} s = {ratio:.3g} dt_c (dt_c = {self.dt_c:.3e} s "
            f"from the {self.dt_c_reason})"
        )
        if code == OVERLAP:
            r = self.particles.radius[i] if i >= 0 else math.nan
            kind = "membrane particle" if i >= 0 and self.particles.kind[i] == 1 else "particle"
            msg = (
                f"unstable {where}: {kind} {i} (r = {r:.3e} m) overlaps {worst:.3g} of the "
                f"smaller radius, above the guard max_overlap_fraction = "
                f"{self.scene['guards']['max_overlap_fraction']}; {dt_note}"
            )
        elif code == NONFINITE:
            msg = (
                f"unstable {where}: particle {i} has a non-finite velocity (NaN or inf); {dt_note}"
            )
        else:
            msg = f"stopped {where}: {code}"
        self.stop_reason = msg
        raise UnstableRunError(msg)

    def _energy_guard(self):
        fraction = self.scene["guards"]["energy_growth_fraction"]
        # scale: the work put in and the energy there was; a floor keeps a resting start
        # (no work yet) from tripping on round-off
        scale = max(self._energy_scale, self.energy_floor)
        if self._energy_excess > fraction * scale:
            t = self.accumulators[2]
            msg = (
                f"unstable at step {self.step} (t = {t:.6e} s): kinetic plus elastic energy "
                f"grew by {self._energy_excess:.3e} J more than the work done and the "
                f"energy dissipated explain (guard energy_growth_fraction = {fraction} of "
                f"{scale:.3e} J); time step {self.dt:.3e} s = {self.dt / self.dt_c:.3g} dt_c"
            )
            self.stop_reason = msg
            raise UnstableRunError(msg)

    def _record(self):
        record = self.measure()
        self.stage_ke_peak = max(self.stage_ke_peak, record["kinetic_relative"])
        if self.store is not None:
            self.store.append(record)
            for label in self._snapshot_due():
                self.snapshots_done.append(label)
                self.store.write_snapshot(
                    self.state_arrays(), self.state_attrs(f"{label[0]}={label[1]}")
                )
        else:
            self.snapshots_done.extend(self._snapshot_due())
        self.last_record = record
        return record

    def record_interval(self):
        """Advance to the next record (or the next scheduled event: a stop or a snapshot),
        record, apply the energy guard; returns the stage's stop reason, or None."""
        every = self.scene["record"]["every_steps"]
        n = every - (self.step % every)
        event = self._steps_to_event()
        if event is not None:
            n = min(n, event)
        # the extra records by displacement leave the guard where it was: the energy growth
        # of a contact's first step, relative to the little work before it, is no instability
        mark = self._steps_to_displacement_mark()
        guard = mark is None or mark >= n
        if mark is not None:
            n = min(n, mark)
        self.advance(n)
        record = self._record()
        if guard:
            self._energy_guard()
        if self.auto_time_step:
            self._auto_records += 1
            if self._auto_records % self._auto_settings()["every_records"] == 0:
                self._update_time_step()
        return self._stage_finished(record)

    def start(self):
        """Prepare the first stage: neighbour list, forces, first record."""
        self._begin_stage(0)
        self._rebuild()
        if self.auto_time_step:
            self._update_time_step()
        self._initialise_integrator()
        self._record()
        self._energy_guard()

    def run(self, progress=None):
        """Run every stage to its stop condition (from wherever the state is)."""
        checkpoint_every = self.scene["checkpoint"]["every_steps"]
        last_checkpoint = self.step
        last_flush = wallclock.perf_counter()
        t0 = wallclock.perf_counter()
        wall_base = self.wall_seconds
        stages = self.scene["stages"]
        while True:
            reason = None
            if self.step > self.stage_start_step:  # resumed inside a stage
                reason = self._stage_finished(self.last_record)
            while reason is None:
                reason = self.record_interval()
                self.wall_seconds = wall_base + wallclock.perf_counter() - t0
                if progress is not None:
                    progress(self)
                if self.store is not None:
                    now = wallclock.perf_counter()
                    if self.step - last_checkpoint >= checkpoint_every:
                        self.store.flush()
                        self.store.write_checkpoint(*self.checkpoint_state())
                        last_checkpoint = self.step
                        last_flush = now
                    elif now - last_flush > 10.0:
                        self.store.flush()
                        last_flush = now
            name = stages[self.stage_index]["name"]
            self.stage_log.append(
                {
                    "name": name,
                    "start_step": self.stage_start_step,
                    "end_step": self.step,
                    "start_time": self.stage_start_time,
                    "end_time": float(self.accumulators[2]),
                    "stop": reason,
                }
            )
            self._stop_at_bound(reason)
            if self.store is not None and self.scene["record"]["snapshot_stage_ends"]:
                self.store.write_snapshot(self.state_arrays(), self.state_attrs(f"end of {name}"))
            if self.stage_index + 1 == len(stages):
                break
            self._begin_stage(self.stage_index + 1)
            if self.auto_time_step:  # membranes may have come in
                self._update_time_step()
        self.wall_seconds = wall_base + wallclock.perf_counter() - t0


class _Progress:
    """A progress bar on a terminal, a plain log line every few seconds otherwise.

    Shows the stage, step, simulated time, steps per second and the stage's ETA, estimated
    from how far the stage is towards its stop condition (displacement, time, axial strain or
    its time limit).
    """

    def __init__(self, mode, name):
        self.mode = mode
        if mode == "auto":
            self.mode = "bar" if sys.stderr.isatty() else "log"
        self.name = name
        self.bar = None
        self.last = -1e9
        self.t0 = wallclock.perf_counter()
        self.step0 = None
        self.stage = None

    def __call__(self, sim):
        if self.mode == "none":
            return
        now = wallclock.perf_counter()
        if self.stage != sim.stage_index:
            self.stage = sim.stage_index
            self.step0 = sim.step
            self.t0 = now
        elapsed = max(now - self.t0, 1e-9)
        rate = (sim.step - self.step0) / elapsed
        name = sim.scene["stages"][sim.stage_index]["name"]
        fraction = sim.stage_progress()
        eta = ""
        if fraction is not None and fraction > 0:
            eta = f", stage {100 * fraction:.0f} %, ETA {elapsed * (1 - fraction) / fraction:.0f} s"
        text = (
            f"{self.name}: stage {name} step {sim.step} t = {sim.accumulators[2]:.4e} s, "
            f"{rate:,.0f} steps/s{eta}"
        )
        if self.mode == "bar":
            from tqdm import tqdm

            if self.bar is None:
                self.bar = tqdm(
                    total=100,
                    unit="%",
                    desc=self.name,
                    file=sys.stderr,
                    bar_format="{desc} {bar} {postfix}",
                )
            self.bar.n = round(100 * fraction) if fraction is not None else 0
            self.bar.set_postfix_str(text.split(": ", 1)[1])
            self.bar.refresh()
        elif now - self.last > 5.0:
            print(text, file=sys.stderr, flush=True)
            self.last = now

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_scene(scene, out_path, *, resume=True, progress=None, overwrite=False):
    """Run a scene and write its store at ``out_path``; returns a summary dict.

    The store is written under ``out_path + '.partial'`` and renamed when the run ends, so an
    existing ``out_path`` is always a finished run. A killed run resumes from its last
    checkpoint when called again (``resume=True``) and ends in the same state, bitwise.
    A guard stop writes the store (status 'stopped', the reason in ``stop_reason``), renames
    it and raises UnstableRunError.

    Before step 1: OUT must not be a plain file; one process at a time writes it (a lock
    beside it, ``solver.lock``; a second writer gets StoreLockedError naming the holder); an
    existing OUT of the same scene is not run again (its summary comes back, key
    ``existing``), one of another scene is refused (StoreError) unless ``overwrite``.
    """
    scene = load_scene(scene)
    out_path = os.fspath(out_path)
    check_out_path(out_path)
    with store_lock(out_path):
        done = existing_run(out_path, scene, overwrite)
        if done is not None:
            return done
        return _run_locked(scene, out_path, resume, progress)


def _run_locked(scene, out_path, resume, progress):
    """run_scene's body, with the store's lock held."""
    partial = out_path + ".partial"
    store = None
    sim = None
    if resume and os.path.exists(partial):
        try:
            store = RunStore.open(partial)
            saved = store.read_checkpoint()
        except Exception:  # unreadable partial store: start again
            store, saved = None, None
        if saved is not None and not same_scene(store.root.attrs.get("scene"), scene):
            warnings.warn(f"{partial} holds a run of another scene: starting afresh", stacklevel=2)
            saved = None
        if saved is not None:
            sim = Simulation(scene, store)
            sim.restore(*saved)
            store.truncate(saved[1]["series_length"])
            snaps = store.root["snapshots"]
            for key in list(snaps.group_keys()):
                if int(key) >= saved[1]["snapshot_count"]:
                    del snaps[key]
            sim.last_record = sim.measure()
    if sim is None:
        sim = Simulation(scene)
        attrs = {
            "scene": sim.scene,
            "versions": _versions(),
            "git_commit": _git_commit(),
            "seed": sim.scene["seed"],
            "time_step": sim.dt,
            "critical_time_step": sim.dt_c,
            "critical_time_step_reason": sim.dt_c_reason,
            "status": "running",
            "stop_reason": None,
            "integrator": sim.scene["integrator"],
        }
        store = RunStore.create(partial, attrs)
        sim.store = store
        sim.start()
    mode = progress or sim.scene["progress"]
    bar = _Progress(mode, sim.scene["name"])
    status = "completed"
    error = None
    try:
        sim.run(progress=bar)
    except UnstableRunError as exc:
        status = "stopped"
        error = exc
    finally:
        bar.close()
    store.flush()
    store.write_group("final", sim.state_arrays(), sim.state_attrs("final"))
    summary = {
        "status": status,
        "stop_reason": sim.stop_reason,
        "steps": int(sim.step),
        "simulated_time": float(sim.accumulators[2]),
        "wall_clock_s": float(sim.wall_seconds),
        "steps_per_second": sim.step / sim.wall_seconds if sim.wall_seconds > 0 else None,
        "particles": int(sim.n),
        "stages": sim.stage_log,
        "rebuilds": int(getattr(sim, "rebuilds", 0)),
    }
    store.set_attrs(summary)
    if "checkpoint" in store.root:
        del store.root["checkpoint"]
    if os.path.exists(out_path):
        shutil.rmtree(out_path)
    os.replace(partial, out_path)
    if error is not None:
        raise error
    return summary
