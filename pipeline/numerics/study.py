"""What both numerics studies read from the config, without running anything: the part of
the config their jobs get, the stability cases, the accuracy specimens, the time steps of a
sweep; and plain values for YAML and JSON. The rules import this module when the workflow is
parsed.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np

from pipeline.scenarios import accuracy_geometry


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


def stability_cases(config: dict) -> dict:
    """The stability cases of the config by name (``numerics_study.stability.cases``)."""
    cases = {}
    for case in config["numerics_study"]["stability"]["cases"]:
        if case["name"] in cases:
            raise ValueError(f"numerics_study.stability.cases: {case['name']!r} twice")
        cases[case["name"]] = {k: v for k, v in case.items() if k != "name"}
    return cases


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


def safe_label(label: str) -> str:
    return label.replace("/", "_").replace(" ", "")


def finite_or_none(v):
    return None if v is None or not np.isfinite(v) else float(v)


def plain(v):
    """numpy scalars and NaN -> plain Python (YAML/JSON-safe)."""
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    return v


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
