"""A tiny preparation config and specimen for the recipe tests (60 disks, 7.5 mm x 15 mm)."""

from __future__ import annotations

import copy

from workflow_helpers import load_config

BOX = {"left": 0.0, "right": 0.0075, "bottom": 0.0, "top": 0.015}


def tiny_config(results_dir: str) -> dict:
    """The quick config, 60 disks, short rests and a short shear."""
    config = copy.deepcopy(load_config("quick.yaml"))
    config["results_dir"] = results_dir
    config["specimen"]["n"] = 60
    config["specimen"]["box"] = dict(BOX)
    prep = config["preparation"]
    prep["rest"] = {"kinetic_energy_fraction": 1.0e-3, "min_time": 0.003, "max_time": 0.03}
    prep["max_tries"] = 2
    config["biaxial"]["isotropic_hold"] = {
        "kinetic_energy_fraction": 1.0e-3,
        "min_time": 0.003,
        "max_time": 0.03,
    }
    config["biaxial"]["max_axial_strain"] = 0.01
    config["record"]["every_steps"] = 50
    config["scenarios"]["walls"]["displacement"] = 0.3e-3
    return config


def make_specimen(config: dict, path: str, seed: int = 0) -> str:
    from pipeline.runs import make_specimen as make

    make(
        {
            "n": config["specimen"]["n"],
            "seed": seed,
            "box": config["specimen"]["box"],
            "grading": config["specimen"]["grading"],
            "density": config["material"]["density"],
            "thickness": config["material"]["thickness"],
        },
        path,
    )
    return path
