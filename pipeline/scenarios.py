"""The scenarios of the study as solver scenes (docs/scene.md): the one place they are defined.

STUDY section 4, in scene terms (SI units; a 2D pressure is N/m):

``walls`` (scenario 1)
    one stage ``walls``: all four walls move inward at ``v`` until each has moved ``u``;
    stops when the bottom wall has moved ``u``.
``membrane`` (scenario 2)
    one stage ``membrane``: side walls replaced by membrane chains at once; the pressure on the
    membranes and on the force-controlled top and bottom walls ramps linearly
    ``0 -> p`` in ``ramp_time``, then holds; stops at rest (translational kinetic energy below
    ``kinetic_energy_fraction`` of its peak, not before ``ramp_time + min_time``, at the latest
    at ``ramp_time + max_time``).
``combined`` (scenario 3)
    stage ``walls`` as scenario 1 at ``v`` to ``u`` (1.8 mm), then stage ``membrane`` as
    scenario 2, the membranes put where the side walls stand.
biaxial test (on every compacted store)
    stage ``isotropic``: constant pressure ``p`` on all sides (membranes for scenarios 2 and 3,
    force-controlled side walls for scenario 1; top and bottom walls force-controlled) until at
    rest; stage ``shear``: top and bottom walls move inward at a constant speed ``v_a`` while the
    lateral pressure stays ``p``, until the axial strain (from the stage start) reaches
    ``max_axial_strain``.
    ``v_a`` follows from the inertial number
    ``I = eps_dot * d50 * sqrt(rho / sigma)``, ``eps_dot = 2 v_a / H``, ``sigma = p / t``
    (the 2D pressure over the unit thickness), so ``v_a = I * H / (2 d50 sqrt(rho t / p))``
    with ``d50`` the mass-median (2D: area-weighted) grain diameter of the compacted specimen
    and ``H`` its height.

The functions return plain dicts (JSON/YAML-serialisable: floats, ints, lists, str).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIDES = ("left", "right", "bottom", "top")


def _f(x) -> float:
    return float(x)


def _servo(config: dict, settings: dict | None = None) -> dict:
    """Servo options of a force-controlled wall (docs/scene.md), from ``settings`` or else
    ``config['servo']``."""
    s = settings if settings is not None else config.get("servo", {})
    out = {"mode": "force"}
    if "time" in s:
        out["servo_time"] = _f(s["time"])
    if "max_speed" in s:
        out["servo_max_speed"] = _f(s["max_speed"])
    return out


def _rest_stop(hold: dict, after: float = 0.0) -> dict:
    """'At rest' stop: kinetic-energy fraction, with min/max stage times shifted by ``after`` s."""
    return {
        "kinetic_energy_fraction": _f(hold["kinetic_energy_fraction"]),
        "min_time": after + _f(hold["min_time"]),
        "max_time": after + _f(hold["max_time"]),
    }


def _base_scene(config: dict, seed: int, particles: dict, box: dict, record: dict) -> dict:
    """The parts every scene shares: material, membrane, numerics, record, checkpoint."""
    num = config["numerics"]
    integrator = {"name": num["integrator"]["name"]}
    if integrator["name"] == "gear5" and "alpha0" in num["integrator"]:
        integrator["alpha0"] = _f(num["integrator"]["alpha0"])
    mat = config["material"]
    scene = {
        "seed": int(seed),
        "particles": particles,
        "material": {
            "density": _f(mat["density"]),
            "thickness": _f(mat["thickness"]),
            "normal_stiffness": _f(mat["normal_stiffness"]),
            "tangential_stiffness": _f(mat["tangential_stiffness"]),
            "normal_damping": _f(mat["normal_damping"]),
            "tangential_damping": _f(mat["tangential_damping"]),
            "friction": {k: _f(v) for k, v in mat["friction"].items()},
            "clip_normal_force": bool(mat["clip_normal_force"]),
        },
        "box": {k: _f(box[k]) for k in SIDES},
        "gravity": [0.0, 0.0],
        "membrane": {k: _f(v) for k, v in config["membrane"].items()},
        "integrator": integrator,
        "time_step": _f(num["time_step"]),
        "allow_large_time_step": bool(num["allow_large_time_step"]),
        "neighbour": {"skin": _f(num["neighbour_skin"])},
        "guards": {k: _f(v) for k, v in num["guards"].items()},
        "record": record,
        "checkpoint": {"every_steps": int(num["checkpoint_every_steps"])},
    }
    return scene


def walls_stage(speed: float, displacement: float) -> dict:
    """Stage ``walls``: all four walls inward at ``speed`` (m/s) until each has moved
    ``displacement`` (m)."""
    wall = {"mode": "velocity", "velocity": _f(speed), "max_displacement": _f(displacement)}
    return {
        "name": "walls",
        "walls": {side: dict(wall) for side in SIDES},
        "stop": {"displacement": _f(displacement), "wall": "bottom"},
    }


def loaded_wall(config: dict, wall_model: str | None) -> dict:
    """Top or bottom wall under the stage pressure: the servo (``servo``, docs/scene.md) or a
    rigid wall of the membrane's inertia per length under p L (``pressure``, STUDY section 8,
    with ``scenarios.wall_model.damping`` [1/s] if given)."""
    if wall_model in (None, "servo"):
        return _servo(config)
    if wall_model != "pressure":
        raise ValueError(f"unknown wall model {wall_model!r} (servo, pressure)")
    wall = {"mode": "pressure"}
    damping = config["scenarios"].get("wall_model", {}).get("damping")
    if damping:
        wall["damping"] = _f(damping)
    return wall


def membrane_stage(config: dict, settings: dict, wall_model: str | None = None) -> dict:
    """Stage ``membrane``: membranes on, pressure ramp ``0 -> p`` in ``ramp_time``, hold to rest;
    the top and bottom walls by ``wall_model`` (:func:`loaded_wall`)."""
    ramp = _f(settings["ramp_time"])
    wall = loaded_wall(config, wall_model)
    return {
        "name": "membrane",
        "membranes": True,
        "pressure": {"time": [0.0, ramp], "value": [0.0, _f(settings["pressure"])]},
        "walls": {"bottom": wall, "top": dict(wall)},
        "stop": _rest_stop(settings["hold"], after=ramp),
    }


def compaction_scene(
    config: dict,
    scenario: str,
    speed: float | None,
    seed: int,
    specimen_store: str,
    wall_model: str | None = None,
) -> dict:
    """Scene of one compaction run.

    Parameters
    ----------
    config : the workflow config (config/config.yaml layout).
    scenario : ``walls``, ``membrane`` or ``combined``.
    speed : wall speed in m/s for ``walls`` (one of ``scenarios.walls.speeds``); ignored by
        ``membrane``; ``None`` or the configured speed for ``combined``.
    seed : specimen seed (recorded in the store).
    specimen_store : path of the specimen store (arrays x, y, radius).
    wall_model : top and bottom walls while the membranes are on (``servo``, ``pressure``;
        None: the servo).
    """
    sc = config["scenarios"]
    record = {
        "every_steps": int(config["record"]["every_steps"]),
        "snapshot_displacements": [_f(u) for u in config["record"]["snapshot_displacements"]],
        "snapshot_times": [_f(t) for t in config["record"].get("snapshot_times", [])],
    }
    if "every_displacement" in config["record"]:  # F(u) at the same resolution for every speed
        record["every_displacement"] = _f(config["record"]["every_displacement"])
    scene = _base_scene(
        config, seed, {"store": str(specimen_store)}, config["specimen"]["box"], record
    )
    if scenario == "walls":
        if speed is None:
            raise ValueError("scenario 'walls' needs a wall speed")
        if not any(abs(_f(speed) - _f(v)) <= 1e-12 for v in sc["walls"]["speeds"]):
            raise ValueError(f"speed {speed} m/s is not in scenarios.walls.speeds")
        stages = [walls_stage(speed, sc["walls"]["displacement"])]
    elif scenario == "membrane":
        stages = [membrane_stage(config, sc["membrane"], wall_model)]
    elif scenario == "combined":
        c = sc["combined"]
        if speed is not None and abs(_f(speed) - _f(c["speed"])) > 1e-12:
            raise ValueError(f"speed {speed} m/s is not scenarios.combined.speed")
        stages = [walls_stage(c["speed"], c["displacement"]), membrane_stage(config, c, wall_model)]
    else:
        raise ValueError(f"unknown scenario {scenario!r} (walls, membrane, combined)")
    scene["stages"] = stages
    return scene


@dataclass(frozen=True)
class CompactedState:
    """What a biaxial scene needs from a compacted run store.

    box : wall lines at the end of the compaction, m (left/right: outermost particle edge
        where membranes replaced the side walls).
    d50 : mass-median (2D: area-weighted) grain diameter, m.
    membranes : True if the run ended with membrane chains (kind == 1 particles).
    seed : the specimen seed recorded in the store.
    """

    box: dict
    d50: float
    membranes: bool
    seed: int


def mass_median_diameter(radius: np.ndarray) -> float:
    """Diameter (m) below which half of the 2D mass (area, r**2) lies: the sieve d50 in 2D."""
    r = np.sort(np.asarray(radius, dtype=float))
    w = np.cumsum(r**2)
    w /= w[-1]
    return float(2.0 * np.interp(0.5, w, r))


def compacted_state_from_arrays(
    wall_positions: dict, x: np.ndarray, radius: np.ndarray, kind: np.ndarray | None, seed: int
) -> CompactedState:
    """:class:`CompactedState` from the last wall positions (m, NaN where a membrane stands)
    and the final particle arrays."""
    x = np.asarray(x, dtype=float)
    radius = np.asarray(radius, dtype=float)
    kind = np.zeros(x.shape, dtype=int) if kind is None else np.asarray(kind)
    grains = kind == 0
    box = {}
    for side in SIDES:
        pos = wall_positions.get(side, np.nan)
        pos = np.nan if pos is None else _f(pos)
        if not np.isfinite(pos):
            if side == "left":
                pos = float(np.min(x - radius))
            elif side == "right":
                pos = float(np.max(x + radius))
            else:
                raise ValueError(f"compacted store has no {side} wall position")
        box[side] = pos
    return CompactedState(
        box=box,
        d50=mass_median_diameter(radius[grains]),
        membranes=bool(np.any(kind == 1)),
        seed=int(seed),
    )


def read_compacted_state(store: str) -> CompactedState:
    """Read :class:`CompactedState` from a compacted run store (docs/store.md): the last values
    of ``series/wall_<side>_position`` and the ``final`` arrays x, radius, kind."""
    import zarr

    root = zarr.open_group(str(store), mode="r")
    series = root["series"]
    walls = {}
    for side in SIDES:
        name = f"wall_{side}_position"
        walls[side] = float(series[name][-1]) if name in series else np.nan
    final = root["final"]
    kind = final["kind"][:] if "kind" in final else None
    seed = root.attrs.get("seed", 0)
    return compacted_state_from_arrays(walls, final["x"][:], final["radius"][:], kind, seed)


def biaxial_wall_speed(config: dict, height: float, d50: float) -> float:
    """Inward speed (m/s) of each of top and bottom wall for the target inertial number.

    ``I = eps_dot d50 sqrt(rho/sigma)`` with ``eps_dot = 2 v / H`` and ``sigma = p / t`` (Pa).
    """
    b = config["biaxial"]
    rho = _f(config["material"]["density"])
    t = _f(config["material"]["thickness"])
    p = _f(b["pressure"])
    eps_dot = _f(b["inertial_number"]) / (d50 * np.sqrt(rho * t / p))
    return float(eps_dot * height / 2.0)


def biaxial_scene_from_state(
    config: dict, scenario: str, compacted_store: str, state: CompactedState
) -> dict:
    """Scene of the biaxial test on a compacted specimen (pure: no I/O)."""
    if scenario not in ("walls", "membrane", "combined"):
        raise ValueError(f"unknown scenario {scenario!r} (walls, membrane, combined)")
    b = config["biaxial"]
    membranes = scenario in ("membrane", "combined")
    if membranes and not state.membranes:
        raise ValueError(f"compacted store {compacted_store} has no membrane particles")
    p = _f(b["pressure"])
    pressure = {"time": [0.0], "value": [p]}
    height = state.box["top"] - state.box["bottom"]
    speed = biaxial_wall_speed(config, height, state.d50)
    travel = _f(b["max_axial_strain"]) * height / 2.0
    record = {
        "every_steps": int(b.get("record_every_steps", config["record"]["every_steps"])),
        "snapshot_displacements": [],
        "snapshot_times": [],
    }
    particles = {"store": str(compacted_store), "group": "final"}
    scene = _base_scene(config, state.seed, particles, state.box, record)
    servo = _servo(config, b.get("servo"))
    isotropic = {"name": "isotropic", "pressure": pressure}
    if membranes:
        isotropic["membranes"] = True
        isotropic["walls"] = {"bottom": dict(servo), "top": dict(servo)}
    else:
        isotropic["walls"] = {side: dict(servo) for side in SIDES}
    isotropic["stop"] = _rest_stop(b["isotropic_hold"])
    # Each wall moves half the axial shortening; the wall limit (twice that) is only a guard,
    # the stage ends on the axial strain measured from its start.
    moving = {"mode": "velocity", "velocity": speed, "max_displacement": 2.0 * travel}
    if "shear_ramp_time" in b:  # the walls accelerate from rest: a speed step is an impact
        moving["ramp_time"] = _f(b["shear_ramp_time"])
    shear = {
        "name": "shear",
        "pressure": pressure,
        "walls": {"bottom": dict(moving), "top": dict(moving)},
        "stop": {"axial_strain": _f(b["max_axial_strain"])},
    }
    if not membranes:
        shear["walls"].update({"left": dict(servo), "right": dict(servo)})
    scene["stages"] = [isotropic, shear]
    return scene


def biaxial_scene(config: dict, scenario: str, compacted_store: str) -> dict:
    """Scene of the biaxial test on the compacted run store ``compacted_store``.

    Particles come from the store's ``final`` group; the box is the final wall positions.
    """
    state = read_compacted_state(compacted_store)
    return biaxial_scene_from_state(config, scenario, compacted_store, state)
