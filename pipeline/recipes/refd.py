"""Friction-controlled compaction (REFD; YADE's triaxial scripts; STUDY section 9).

The generated specimen is compacted isotropically by the four force-controlled walls at
``biaxial.pressure`` with a preparation friction mu_prep. mu_prep starts at the test value
and steps down through ``preparation.refd.friction_steps``: each step holds p until at rest,
or stops as soon as the area fraction reaches the target. Each step is a solver run started
from the last one's final state (positions and velocities carry over; the tangential springs
of the contacts start again from zero). Then friction is set back to ``material.friction``
and the specimen brought to rest under p again (the isotropic stage that ends every recipe).
The area fraction reached is measured at that rest; the one of mu_prep = mu is the loosest
this recipe gives, that of mu_prep = 0 the densest.
"""

from __future__ import annotations

import os

from pipeline.recipes import common

CONTROL = "preparation_friction"


def steps(config: dict) -> list[float]:
    """The mu_prep sequence, descending from the test friction."""
    mu = float(config["material"]["friction"]["particle_particle"])
    values = [float(v) for v in config["preparation"]["refd"]["friction_steps"]]
    return [mu] + sorted({v for v in values if v < mu}, reverse=True)


def stage(config: dict, mu_prep: float, target: float) -> dict:
    """One friction step: all four walls at p until at rest or the area fraction reaches
    ``target``."""
    p = float(config["biaxial"]["pressure"])
    stop = common.rest_stop(config)
    stop["area_fraction"] = float(target)
    return {
        "name": f"compact_mu{mu_prep:g}",
        "pressure": {"time": [0.0], "value": [p]},
        "walls": common.pressure_walls(config),
        "stop": stop,
    }


def prepare(config, target, seed, specimen_store, work_dir):
    """Step mu_prep down until the area fraction under p reaches ``target``; then the
    isotropic stage at p with the test friction. Returns (trial, [trial], status, message)."""
    tolerance = float(config["preparation"]["tolerance"])
    box = {k: float(v) for k, v in config["specimen"]["box"].items()}
    particles = {"store": str(specimen_store)}
    stores = []
    reached = []
    for k, mu_prep in enumerate(steps(config)):
        scene = common.scene(
            config, seed, particles, box, [stage(config, mu_prep, target)], friction=mu_prep
        )
        store = os.path.join(work_dir, f"step{k}_mu{mu_prep:g}.zarr")
        common.run_store(scene, store)
        stores.append(store)
        phi = common.last_area_fraction(store)
        reached.append((mu_prep, phi))
        if phi >= target - tolerance:
            break
        state = common.final_particles(store)
        particles = common.inline(state)
        box = state["box"]

    def recipe(config_, control, seed_, specimen_store_, work_dir_):
        return stores, {"friction_steps_run": [m for m, _ in reached]}

    trial = common.prepare_once(recipe, config, reached[-1][0], seed, specimen_store, work_dir)
    status, message = "reached", ""
    if abs(trial.area_fraction - target) > tolerance:
        status = "out_of_reach"
        message = (
            f"target area fraction {target:.4f} is out of reach with friction steps "
            f"{[m for m, _ in reached]}: under p the steps reached "
            f"{', '.join(f'{phi:.4f} (mu_prep {m:g})' for m, phi in reached)}; after the reset "
            f"to the test friction {trial.area_fraction:.4f}"
        )
    return trial, [trial], status, message
