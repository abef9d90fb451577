"""Preparation recipes (STUDY section 9, issue: preparation beyond the paper), one module
each, and :func:`prepare`, which runs one recipe to one target area fraction.

=================== ================================================= =====================
recipe              what                                              control
=================== ================================================= =====================
radius_expansion    radii grow in fixed walls, relax                  growth area fraction
refd                servo walls at p, mu_prep stepped down            mu_prep (in one history)
deposition          rained under gravity, top wall servoed to p       mu_prep
ucm_linear          5 layers, plate to undercompacted heights         plate area fraction
ucm_nonlinear       the same with the nonlinear criterion             plate area fraction
walls               the paper's scenario 1                            none
membrane            the paper's scenario 2                            none
combined            the paper's scenario 3                            none
=================== ================================================= =====================

Every recipe ends with the specimen at rest under p on all sides with the test's friction
(:func:`pipeline.recipes.common.isotropic_scene`): the density reached is measured there.
"""

from __future__ import annotations

import json
import os
import shutil

from pipeline.recipes import common, deposition, paper, radius_expansion, refd, ucm

SEARCHED = {
    "radius_expansion": (radius_expansion, radius_expansion.run),
    "deposition": (deposition, deposition.run),
    "ucm_linear": (ucm, ucm.recipe("linear")),
    "ucm_nonlinear": (ucm, ucm.recipe("nonlinear")),
}
PAPER = ("walls", "membrane", "combined")
RECIPES = ("radius_expansion", "refd", "deposition", "ucm_linear", "ucm_nonlinear", *PAPER)


def has_target(recipe: str) -> bool:
    """Whether the recipe is run to target densities (the paper's scenarios are not)."""
    return recipe not in PAPER


def prepare(
    config: dict, recipe: str, target: float | None, seed: int, specimen_store: str, work_dir: str
) -> dict:
    """Prepare one specimen by ``recipe`` to ``target`` (area fraction after the isotropic
    stage at p; None for the paper's scenarios). Returns a summary: status (``reached``,
    ``out_of_reach`` or ``as_reached``), message, the area fraction reached, the control
    value used, the tries, the preparation's wall-clock and simulated time and steps (the
    chosen try; ``*_all`` over every try) and the prepared store (the chosen try's last)."""
    if recipe not in RECIPES:
        raise ValueError(f"unknown preparation recipe {recipe!r}: one of {RECIPES}")
    s = config["preparation"]
    tolerance = float(s["tolerance"])
    status, message = "reached", ""
    if recipe in PAPER:
        trial = common.prepare_once(
            paper.recipe(recipe),
            config,
            float("nan"),
            seed,
            specimen_store,
            os.path.join(work_dir, "try0"),
        )
        trials = [trial]
        status = "as_reached"
    elif recipe == "refd":
        trial, trials, status, message = refd.prepare(
            config, float(target), seed, specimen_store, work_dir
        )
    else:
        module, run = SEARCHED[recipe]

        def evaluate(control):
            # named by the control value: a rerun of the job reuses exactly the same tries
            directory = os.path.join(work_dir, f"control{control:.12g}")
            return common.prepare_once(run, config, control, seed, specimen_store, directory)

        try:
            trial, trials = common.search(
                evaluate,
                float(target),
                module.bounds(config, target),
                module.first_control(config, target),
                module.INCREASING,
                tolerance,
                int(s["max_tries"]),
                module.SLOPE,
            )
            if abs(trial.area_fraction - target) > tolerance:
                status = "not_reached"
                message = (
                    f"target {target:.4f} not reached within +-{tolerance} in "
                    f"{len(trials)} tries: best {trial.area_fraction:.4f}"
                )
        except common.TargetOutOfReach as err:
            trials = err.trials
            trial = min(trials, key=lambda t: abs(t.area_fraction - target))
            status, message = "out_of_reach", str(err)
    if message:
        print(f"{recipe} seed {seed}: {message}", flush=True)
    return {
        "recipe": recipe,
        "target": float("nan") if target is None else float(target),
        "seed": int(seed),
        "status": status,
        "message": message,
        "area_fraction": trial.area_fraction,
        "control": trial.control,
        "tries": len(trials),
        "tried": [[t.control, t.area_fraction] for t in trials],
        "wall_clock_s": trial.wall_clock_s,
        "simulated_time_s": trial.simulated_time_s,
        "steps": trial.steps,
        "wall_clock_s_all": sum(t.wall_clock_s for t in trials),
        "prepared_store": trial.stores[-1],
        "stores": trial.stores,
        "info": trial.extra,
    }


def prepare_to(config, recipe, target, seed, specimen_store, work_dir, out_store, out_json):
    """:func:`prepare`, then copy the prepared store to ``out_store`` and write the summary
    to ``out_json`` (the files of the workflow's rule)."""
    summary = prepare(config, recipe, target, seed, specimen_store, work_dir)
    tmp = out_store + ".tmp"
    if os.path.exists(tmp):
        shutil.rmtree(tmp)
    shutil.copytree(summary["prepared_store"], tmp)
    os.replace(tmp, out_store)
    with open(out_json, "w") as fh:
        json.dump(summary, fh, indent=1)
    return summary
