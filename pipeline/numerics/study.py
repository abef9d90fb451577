"""What both numerics studies share: the part of the config their jobs read, the time steps
of a sweep, timed solver runs, and plain values for YAML and JSON.
"""

from __future__ import annotations

import copy
import json
import warnings
from pathlib import Path

import numpy as np

from pipeline.numerics.theory import integrator_scene
from pipeline.stores import read_attrs
from solver import Simulation, UnstableRunError, run_scene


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


def warm_up() -> None:
    """Load the solver's compiled kernels (numba cache) so that no timed run pays for it."""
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
    best = None
    for _ in range(max(1, int(repeats))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                summary = run_scene(scene, store, resume=False, progress="none", overwrite=True)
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
