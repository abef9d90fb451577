"""The outputs of the numerics rules: the tables, the recommendation and the no-silent-garbage
check of ``accuracy`` and ``stability`` (their figures are drawn from these tables by
:mod:`pipeline.figures.numerics_files`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import yaml

from pipeline.numerics.accuracy import macro_table, recommend, work_precision_table
from pipeline.numerics.packing import add_packing_limits
from pipeline.numerics.stability import assert_no_silent_garbage, check_map, stability_limits
from pipeline.numerics.study import plain, write_json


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
    """Rule ``accuracy_tables``: the tidy work-precision table, the runs table and the
    recommendation (YAML), from the micro table and the run tables of the sweep, reference
    and spread jobs; ``servo_times`` (name: s) go into the notes. Returns the
    recommendation. Rule ``accuracy_figure`` draws the figure from these files."""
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
        yaml.safe_dump(plain(rec), fh, sort_keys=False)
    print(yaml.safe_dump(plain(rec), sort_keys=False), flush=True)
    return rec


def write_stability(cell_tables: list[str], outputs: dict, dpi: int = 150) -> dict:
    """Rule ``stability_tables``: the map and limits tables and the no-silent-garbage check
    (written to ``outputs['check']``, then raised as SilentGarbageError if it fails); rule
    ``stability_figure`` draws the figure from the tables."""
    cells = pd.concat([pd.read_csv(p) for p in cell_tables], ignore_index=True)
    limits = stability_limits(cells)
    # the loaded packing's own limit beside the single-contact theory (pipeline/numerics/packing.py)
    limits = add_packing_limits(limits, cells)
    Path(outputs["map"]).parent.mkdir(parents=True, exist_ok=True)
    cells.to_csv(outputs["map"], index=False)
    limits.to_csv(outputs["limits"], index=False)
    summary = check_map(cells)
    write_json(summary, outputs["check"])
    print(limits.to_string(), flush=True)
    print(json.dumps(plain(summary), indent=2), flush=True)
    assert_no_silent_garbage(summary)
    return summary
