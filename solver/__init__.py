"""biaxdem solver: a 2D DEM engine for disks, rigid walls and flexible membranes.

Python API::

    from solver import run_scene
    summary = run_scene("scene.yaml", "out.zarr")

The numerical kernels live in ``solver.kernels``; ``solver.run`` orchestrates them.
"""

__version__ = "0.1.0"

from .run import Simulation, UnstableRunError, run_scene  # noqa: E402
from .scene import SceneError, load_scene  # noqa: E402

__all__ = ["Simulation", "UnstableRunError", "SceneError", "run_scene", "load_scene", "__version__"]
