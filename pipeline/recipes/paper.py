"""The paper's three scenarios as preparation recipes (STUDY section 4): ``walls``
(scenario 1 at ``preparation.paper.walls_speed``), ``membrane`` (scenario 2) and ``combined``
(scenario 3), exactly as the compaction study runs them (``pipeline.scenarios``). They have no
control: their area fraction after the isotropic stage at p is what they reach.
"""

from __future__ import annotations

import os

from pipeline import scenarios
from pipeline.recipes.common import run_store


def recipe(scenario: str):
    """The recipe that runs the paper's ``scenario``."""

    def run(config, control, seed, specimen_store, work_dir):
        speed = None
        if scenario == "walls":
            speed = float(config["preparation"]["paper"]["walls_speed"])
            config = dict(config, scenarios=dict(config["scenarios"]))
            config["scenarios"]["walls"] = dict(config["scenarios"]["walls"], speeds=[speed])
        scene = scenarios.compaction_scene(config, scenario, speed, seed, specimen_store)
        scene["record"]["snapshot_displacements"] = []
        store = os.path.join(work_dir, f"{scenario}.zarr")

        run_store(scene, store)
        return [store], {"scenario": scenario, "speed": speed}

    return run
