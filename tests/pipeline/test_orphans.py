"""A solver job ends when the workflow that started it dies: killing the main snakemake
process (SIGKILL: no chance to clean up) leaves no compaction run going on beside a rerun."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from workflow_helpers import ROOT

pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")


def children(pid):
    """Ids of the live processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_killing_the_workflow_ends_its_solver_job(tmp_path):
    results = tmp_path / "results"
    slow = tmp_path / "slow.yaml"
    # a wall speed of 1 mm/s: the compaction to 1 mm takes 1 s of simulated time (minutes)
    slow.write_text(
        "scenarios:\n  walls:\n    speeds: [0.05, 0.001]\n"
        "animations: {fps: 10, width_px: 320, dpi: 80, runs: []}\n"
    )
    target = results / "compaction" / "walls" / "v0.001" / "seed0.zarr"
    exe = Path(sys.executable).with_name("snakemake")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in [str(ROOT), env.get("PYTHONPATH", "")] if p)
    env.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))
    cmd = [
        str(exe), "--snakefile", str(ROOT / "Snakefile"), str(target), "--cores", "1",
        "--nolock", "--configfile", str(ROOT / "config" / "quick.yaml"), str(slow),
        "--config", f"results_dir={results}",
    ]  # fmt: skip
    main = subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    jobs = []
    try:
        partial = Path(str(target) + ".partial")
        deadline = time.monotonic() + 300
        while not partial.is_dir():
            assert main.poll() is None, "the workflow ended before the compaction started"
            assert time.monotonic() < deadline, "the compaction did not start within 300 s"
            time.sleep(0.2)
        jobs = children(main.pid)
        assert jobs, "no job process under the workflow"
        main.send_signal(signal.SIGKILL)
        main.wait(timeout=30)
        deadline = time.monotonic() + 60
        while any(alive(pid) for pid in jobs) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = [pid for pid in jobs if alive(pid)]
        assert not left, f"job processes {left} outlived the workflow"
        assert not target.exists()  # it ended as a kill does: the partial store stays
        assert partial.is_dir()
    finally:
        if main.poll() is None:
            main.kill()
            main.wait()
        for pid in jobs:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
