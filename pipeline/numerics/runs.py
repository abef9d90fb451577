"""Solver runs of the numerics studies: loading the compiled kernels before anything is
timed, and a scene run into a store with its best wall-clock time over repeats.
"""

from __future__ import annotations

import warnings

from pipeline.numerics.theory import integrator_scene
from pipeline.stores import read_attrs
from solver import Simulation, UnstableRunError, run_scene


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
