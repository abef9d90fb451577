"""Reading run and specimen stores (docs/store.md) into numpy arrays and pandas frames.

Read-only; the layout itself belongs to the solver (``solver/store.py``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pandas as pd

SNAPSHOT_ARRAYS = (
    "x",
    "y",
    "radius",
    "vx",
    "vy",
    "omega",
    "kind",
    "contact_i",
    "contact_j",
    "contact_normal_force",
    "contact_tangential_force",
)


@dataclass(frozen=True)
class RunRef:
    """A run store and what it stands for: scenario, case label, wall speed (m/s; NaN if
    none), seed."""

    path: str
    scenario: str
    case: str
    speed: float
    seed: int


_RUN_PATH = re.compile(
    r"(?P<scenario>[^/\\]+)[/\\](?P<case>[^/\\]+)[/\\]seed(?P<seed>\d+)\.zarr/?$"
)


def parse_run_path(path: str) -> RunRef:
    """:class:`RunRef` from a path ``.../{scenario}/{case}/seed{seed}.zarr``."""
    m = _RUN_PATH.search(str(path))
    if m is None:
        raise ValueError(f"not a run store path .../scenario/case/seedN.zarr: {path}")
    case = m["case"]
    # a compared wall model's case has a suffix: v0.01_servo
    speed = float(case[1:].split("_")[0]) if case.startswith("v") else float("nan")
    return RunRef(str(path), m["scenario"], case, speed, int(m["seed"]))


def open_store(path: str):
    """Open a zarr v3 store read-only."""
    import zarr

    return zarr.open_group(str(path), mode="r")


def read_series(path: str) -> pd.DataFrame:
    """The ``series`` group as a frame, one row per record, one column per series."""
    series = open_store(path)["series"]
    cols = {name: np.asarray(arr[:], dtype=float) for name, arr in series.arrays()}
    n = min((len(v) for v in cols.values()), default=0)
    return pd.DataFrame({k: v[:n] for k, v in sorted(cols.items())})


def read_group(path: str, group: str) -> dict:
    """All arrays of a group (``final`` or ``snapshots/<k>``) as numpy, plus its attrs
    under the key ``"attrs"``."""
    g = open_store(path)[group]
    out = {name: np.asarray(arr[:]) for name, arr in g.arrays()}
    out["attrs"] = dict(g.attrs)
    return out


def read_attrs(path: str) -> dict:
    """Root attributes of a store."""
    return dict(open_store(path).attrs)


def find_snapshot(path: str, displacement: float, rtol: float = 1e-6) -> str | None:
    """Group path of the first snapshot taken at wall displacement ``displacement`` (m), or
    None when the run never reached it. A wall the solver cannot schedule exactly (a servo or
    pressure wall) passes the mark between two records: its snapshot is the one labelled
    with the mark (``displacement=<u>``)."""
    root = open_store(path)
    if "snapshots" not in root:
        return None
    found = []
    label = f"displacement={float(displacement)!r}"
    for name, g in root["snapshots"].groups():
        d = g.attrs.get("displacement")
        exact = d is not None and np.isclose(float(d), displacement, rtol=rtol, atol=1e-12)
        if exact or g.attrs.get("label") == label:
            found.append((float(g.attrs.get("step", 0)), name))
    if not found:
        return None
    return f"snapshots/{min(found)[1]}"


def last_wall_positions(series: pd.DataFrame) -> dict:
    """Last recorded position (m) of each wall; NaN where a membrane replaced it."""
    out = {}
    for side in ("left", "right", "bottom", "top"):
        col = f"wall_{side}_position"
        out[side] = float(series[col].iloc[-1]) if col in series and len(series) else np.nan
    return out
