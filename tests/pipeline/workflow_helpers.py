"""Helpers of the workflow tests: the repo root, configs, and a Snakemake runner.

A module of its own (not conftest.py): the solver tests have a conftest too, and a test that
imported ``conftest`` by name would get whichever was collected first.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent


def load_config(name: str = "config.yaml") -> dict:
    """A config file of the repo, as Snakemake would see it (quick.yaml merged over the
    study config)."""
    base = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if name == "config.yaml":
        return base
    return merge(base, yaml.safe_load((ROOT / "config" / name).read_text()))


def merge(base: dict, over: dict) -> dict:
    """Recursive dict update, as Snakemake merges --configfile over configfile:."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def snakemake(*args, cwd=ROOT, env_extra=None, timeout=1800) -> subprocess.CompletedProcess:
    """Run the venv's snakemake on the repo's Snakefile; returns the completed process.
    Targets go first in ``args``: --config and --configfile take every value after them."""
    exe = Path(sys.executable).with_name("snakemake")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([p for p in [str(ROOT), env.get("PYTHONPATH", "")] if p])
    env.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))
    if env_extra:
        env.update(env_extra)
    cmd = [str(exe), "--snakefile", str(ROOT / "Snakefile"), *args]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
