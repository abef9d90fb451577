"""Benchmark of the DEM time step: ``python -m solver.bench`` (docs/benchmark.md).

Measures, single-threaded, the cost of ``Simulation.advance`` on the 2658-disk reference
specimen (5 cm x 10 cm box, four frictionless walls moving inward at 0.01 m/s) for Verlet,
Gear-5 and a frictionless Verlet scene, the per-contact cost in a dense packing, the cost per
particle-step of periodically tiled specimens of 1e4 to 1e6 disks, and the JIT compile time
(cold and cached, each in a fresh interpreter). ``--profile`` times the kernels of one step
one by one instead. This is a command, not a test: it asserts nothing about the numbers.
"""

import argparse
import copy
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REFERENCE_NAME = "reference-2658.csv"
ENV_VAR = "BIAXDEM_REFERENCE_PARTICLES"
REFERENCE_N = 2658
BOX = {"left": 0.0, "right": 0.05, "bottom": 0.0, "top": 0.10}  # m
TIME_STEP = 1.0e-7  # s
WALL_SPEED = 0.01  # m/s, inward
MAX_DISPLACEMENT = 3.0e-3  # m
DENSE_SPEED = 0.5  # m/s, inward, to prepare the dense packing
DENSE_DISPLACEMENT = 3.0e-3  # m, per wall
DEFAULT_STEPS = 20_000
DEFAULT_WARMUP = 300
DEFAULT_START_STEPS = 500
DEFAULT_REPEATS = 3
DEFAULT_SIZES = "1e4,1e5,1e6"
CONTACT_SAMPLES = 10
# particle-steps per timed repeat for the scaling sizes: N * steps is capped at this
FULL_BUDGET = 1.0e9
QUICK_BUDGET = 2.0e8
MIN_SCALING_STEPS = 50

MATERIAL = {
    "density": 2600.0,  # kg/m^3
    "thickness": 1.0,  # m
    "normal_stiffness": 1.5e6,  # N/m
    "tangential_stiffness": 1.0e6,  # N/m
    "normal_damping": 500.0,  # 1/s
    "tangential_damping": 500.0,  # 1/s
}

# name: (integrator, particle-particle friction, dense packing)
CONFIGS = {
    "verlet": ("verlet", 0.5, False),
    "gear5": ("gear5", 0.5, False),
    "verlet-frictionless-walls-only": ("verlet", 0.0, False),
    "verlet-dense": ("verlet", 0.5, True),
}
# configurations whose compile time is measured in subprocesses; the others share the code
COMPILED = ("verlet", "gear5", "verlet-frictionless-walls-only")

TARGETS = {
    "verlet_us_per_step": 30.0,  # loose reference state
    "dense_ns_per_contact": 20.0,
    "gear5_over_verlet": 1.4,
    "scaling_ratio_1e6": 1.5,
}

KEYS = (
    "name",
    "integrator",
    "particles",
    "steps",
    "us_per_step",
    "particle_steps_per_second",
    "contacts_per_step",
    "compile_seconds_cold",
    "compile_seconds_cached",
)


# -- particles ------------------------------------------------------------------------------
def read_particles_csv(path):
    """Disks of a CSV file with a header naming columns x, y, r (m): (x, y, r) arrays."""
    with open(path) as fh:
        header = [h.strip().lower() for h in fh.readline().split(",")]
    missing = [c for c in ("x", "y", "r") if c not in header]
    if missing:
        raise ValueError(f"{path}: the header needs columns x, y, r (missing {missing})")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    cols = [header.index(c) for c in ("x", "y", "r")]
    x, y, r = (np.ascontiguousarray(data[:, c], dtype=np.float64) for c in cols)
    if x.size == 0 or np.any(r <= 0.0) or not np.all(np.isfinite(data[:, cols])):
        raise ValueError(f"{path}: need at least one disk, finite values and r > 0")
    return x, y, r


def write_particles_csv(path, x, y, r):
    np.savetxt(path, np.column_stack([x, y, r]), delimiter=",", header="x,y,r", comments="")


def reference_path(argument):
    """The reference CSV: ``--particles``, else $BIAXDEM_REFERENCE_PARTICLES (a file, or a
    directory holding reference-2658.csv), else None (a specimen is generated)."""
    if argument:
        return Path(argument), "--particles"
    env = os.environ.get(ENV_VAR)
    if env:
        path = Path(env)
        if path.is_dir():
            path = path / REFERENCE_NAME
        return path, f"${ENV_VAR}"
    return None, None


def load_reference(argument):
    """(x, y, r, box, source, note) of the reference case, spatially sorted."""
    from .specimen import spatial_order

    path, how = reference_path(argument)
    note = ""
    if path is None:
        from .specimen import generate_specimen

        spec = generate_specimen(n=REFERENCE_N, seed=0)
        x, y, r, box = spec.x, spec.y, spec.radius, dict(spec.box)
        source = "generated: solver.specimen.generate_specimen(n=2658, seed=0)"
        note = (
            f"no reference file (--particles or ${ENV_VAR}): generated specimen, area fraction "
            f"{spec.area_fraction:.3f} rather than the reference's 0.72"
        )
    else:
        if not path.is_file():
            raise FileNotFoundError(f"reference particles {path} (from {how}) not found")
        x, y, r = read_particles_csv(path)
        box = dict(BOX)
        source = f"{path.name} (from {how})"
        outside = (
            (x - r < box["left"]) | (x + r > box["right"]) | (y - r < box["bottom"])
            | (y + r > box["top"])
        )  # fmt: skip
        if np.any(outside):
            raise ValueError(f"{path}: {int(outside.sum())} disks reach outside the box {box}")
    order = spatial_order(x, y, r, box)
    return x[order], y[order], r[order], box, source, note


def area_fraction(r, box):
    return float(
        np.sum(np.pi * r**2) / ((box["right"] - box["left"]) * (box["top"] - box["bottom"]))
    )


def tile(x, y, r, box, n):
    """Exactly ``n`` disks from copies of the reference cell ``box`` shifted by multiples of
    its size, in columns and rows as close to a square domain as possible, sorted spatially
    (row-major cells of side 2 r_max) and cropped to the first ``n`` in that order.

    Returns (x, y, r, box): the box is the tiled domain, its top wall lowered to the
    cropped disks (with the reference's top gap) so the density stays the reference's.
    """
    from .specimen import spatial_order

    width = box["right"] - box["left"]
    height = box["top"] - box["bottom"]
    side = math.sqrt(n / x.size * width * height)
    nx = max(1, round(side / width))
    ny = max(1, math.ceil(n / (nx * x.size)))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    shift_x = (ix.ravel() * width)[:, None]
    shift_y = (iy.ravel() * height)[:, None]
    tx = ((x - box["left"])[None, :] + shift_x).ravel()
    ty = ((y - box["bottom"])[None, :] + shift_y).ravel()
    tr = np.broadcast_to(r[None, :], (nx * ny, r.size)).ravel().copy()
    domain = {"left": 0.0, "right": nx * width, "bottom": 0.0, "top": ny * height}
    order = spatial_order(tx, ty, tr, domain)[:n]
    tx, ty, tr = tx[order], ty[order], tr[order]
    top_gap = max(box["top"] - float(np.max(y + r)), 0.0)
    domain["top"] = min(domain["top"], float(np.max(ty + tr)) + top_gap)
    return tx, ty, tr, domain


# -- scenes ---------------------------------------------------------------------------------
def write_store(path, x, y, r):
    """A minimal specimen store (arrays x, y, radius) a scene can load."""
    import zarr

    root = zarr.open_group(str(path), mode="w", zarr_format=3)
    for name, data in (("x", x), ("y", y), ("radius", r)):
        data = np.ascontiguousarray(data, dtype=np.float64)
        root.create_array(name, data=data, chunks=(max(data.size, 1),))
    return str(path)


def make_scene(name, store, box, speed=WALL_SPEED, displacement=MAX_DISPLACEMENT):
    """The benchmark scene of configuration ``name`` on the particles of ``store``: only what
    the configuration needs (no gravity, no membranes; friction only where it is used)."""
    integrator, mu, _ = CONFIGS[name]
    wall = {"mode": "velocity", "velocity": speed, "max_displacement": displacement}
    return {
        "name": f"bench-{name}",
        "particles": {"store": store},
        "material": {
            **MATERIAL,
            "friction": {"particle_particle": mu, "particle_wall": 0.0, "particle_membrane": 0.0},
        },
        "box": dict(box),
        "gravity": [0.0, 0.0],
        "integrator": (
            {"name": "gear5", "alpha0": 3.0 / 16.0} if integrator == "gear5" else {"name": "verlet"}
        ),
        "time_step": TIME_STEP,
        "progress": "none",
        "stages": [
            {
                "name": "compression",
                "walls": {side: dict(wall) for side in ("left", "right", "bottom", "top")},
                "stop": {"displacement": displacement, "wall": "bottom"},
            }
        ],
    }


def start_simulation(scene):
    from .run import Simulation

    sim = Simulation(scene)
    sim.start()
    return sim


def compress(sim, displacement, speed):
    """Advance until the velocity walls have moved ``displacement`` and stopped."""
    steps = int(math.ceil(displacement / (speed * sim.dt))) + 1
    sim.advance(steps)
    return steps


# -- measurements ---------------------------------------------------------------------------
def contact_counts(sim):
    nb = sim.neighbours
    pairs = int(nb.neighbour.shape[0])
    contacts = int(np.count_nonzero(nb.normal_force > 0.0))
    walls = int(np.count_nonzero(sim.walls.normal_force_pair > 0.0))
    return contacts, pairs, walls


def time_once(warm, steps):
    """One ``advance(steps)`` from a copy of the warm state: (wall seconds by perf_counter,
    CPU seconds of this thread, rebuilds). The CPU time leaves out the time the process was
    descheduled, which other processes on a loaded machine cause."""
    sim = copy.deepcopy(warm)
    before = sim.rebuilds
    c0 = time.thread_time()
    t0 = time.perf_counter()
    sim.advance(steps)
    seconds = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    return seconds, cpu, sim.rebuilds - before


def time_interleaved(runs, repeats):
    """``runs``: {key: (warm simulation, steps)}. Repeat ``repeats`` times, one run of each
    key per round, so that a burst of load from other processes hits all of them alike.
    Returns {key: (wall seconds list, rebuilds list, CPU seconds list)}."""
    out = {key: ([], [], []) for key in runs}
    for _ in range(repeats):
        for key, (warm, steps) in runs.items():
            seconds, cpu, rebuilds = time_once(warm, steps)
            out[key][0].append(seconds)
            out[key][1].append(rebuilds)
            out[key][2].append(cpu)
    return out


def sample_contacts(warm, steps, samples=CONTACT_SAMPLES):
    """Mean contacts (normal force > 0), neighbour pairs and wall contacts over the run,
    sampled at its start and after each of ``samples`` equal chunks (an untimed replay)."""
    sim = copy.deepcopy(warm)
    rows = [contact_counts(sim)]
    marks = np.linspace(0, steps, samples + 1).round().astype(int)
    for a, b in zip(marks[:-1], marks[1:], strict=True):
        if b > a:
            sim.advance(int(b - a))
            rows.append(contact_counts(sim))
    rows = np.array(rows, dtype=float)
    return rows.mean(axis=0), len(rows)


def load_average():
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return None


def benchmark(name, warm, steps, repeats, extra=None):
    """One record: best and median time per step, throughput and contacts."""
    load_before = load_average()
    ((seconds, rebuilds, cpu),) = time_interleaved({name: (warm, steps)}, repeats).values()
    return make_record(name, warm, steps, seconds, rebuilds, cpu, extra, load_before)


def make_record(
    name, warm, steps, seconds, rebuilds, cpu, extra=None, load_before=None, contact_sample=None
):
    """The record of timed repeats ``seconds`` of ``steps`` steps from ``warm``; counts the
    contacts in an untimed replay, unless ``contact_sample`` (what :func:`sample_contacts`
    returns) comes from a replay of the same run already."""
    repeats = len(seconds)
    if contact_sample is None:
        contact_sample = sample_contacts(warm, steps)
    (contacts, pairs, walls), samples = contact_sample
    best = min(seconds)
    median = statistics.median(seconds)
    n = int(warm.n)
    us = best / steps * 1e6
    record = {
        "name": name,
        "integrator": warm.scene["integrator"]["name"],
        "particles": n,
        "steps": int(steps),
        "us_per_step": us,
        "us_per_step_median": median / steps * 1e6,
        "us_per_step_all": [s / steps * 1e6 for s in seconds],
        "cpu_us_per_step": min(cpu) / steps * 1e6,
        "cpu_us_per_step_all": [c / steps * 1e6 for c in cpu],
        "particle_steps_per_second": n * steps / best,
        "ns_per_particle_step": best / steps / n * 1e9,
        "contacts_per_step": float(contacts),
        "neighbour_pairs_per_step": float(pairs),
        "wall_contacts_per_step": float(walls),
        "contact_fraction_of_pairs": float(contacts / pairs) if pairs else 0.0,
        "contact_samples": samples,
        "ns_per_contact": best / steps / contacts * 1e9 if contacts > 0 else None,
        "rebuilds_per_repeat": int(max(rebuilds)),
        "repeats": int(repeats),
        "compile_seconds_cold": None,
        "compile_seconds_cached": None,
        "friction_particle_particle": warm.material.friction_particle_particle,
        "area_fraction": area_fraction(
            warm.particles.radius,
            {
                "left": warm.walls.position[0],
                "right": warm.walls.position[1],
                "bottom": warm.walls.position[2],
                "top": warm.walls.position[3],
            },
        ),
        "threads": 1,
        "load_average_1min": [load_before, load_average()],
    }
    record.update(extra or {})
    return record


def minimal_record(warm, steps, repeats, start_steps=0):
    """The record of the calibration kernel (``solver/bench_minimal.py``) run from the warm
    Verlet reference state over the same steps (and the first ``start_steps``), best of
    ``repeats``."""
    from .bench_minimal import MinimalRun

    base = MinimalRun(warm, WALL_SPEED)
    base.advance(1)  # compile or load the JIT code
    base = MinimalRun(warm, WALL_SPEED)

    def timed(n):
        seconds, cpu = [], []
        for _ in range(repeats):
            run = copy.deepcopy(base)
            c0 = time.thread_time()
            t0 = time.perf_counter()
            run.advance(n)
            seconds.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)
        return seconds, cpu

    seconds, cpu = timed(steps)
    run = copy.deepcopy(base)
    counts = [run.contacts()]
    marks = np.linspace(0, steps, CONTACT_SAMPLES + 1).round().astype(int)
    for a, b in zip(marks[:-1], marks[1:], strict=True):
        run.advance(int(b - a))
        counts.append(run.contacts())
    best = min(seconds)
    n = int(warm.n)
    contacts = float(np.mean(counts))
    record = {
        "name": "minimal-kernel",
        "integrator": "verlet",
        "particles": n,
        "steps": int(steps),
        "us_per_step": best / steps * 1e6,
        "us_per_step_median": statistics.median(seconds) / steps * 1e6,
        "us_per_step_all": [t / steps * 1e6 for t in seconds],
        "cpu_us_per_step": min(cpu) / steps * 1e6,
        "particle_steps_per_second": n * steps / best,
        "ns_per_particle_step": best / steps / n * 1e9,
        "contacts_per_step": contacts,
        "neighbour_pairs_per_step": float(base.neighbour.shape[0]),
        "ns_per_contact": best / steps / contacts * 1e9 if contacts > 0 else None,
        "rebuilds_per_repeat": int(run.rebuilds),
        "compile_seconds_cold": None,
        "compile_seconds_cached": None,
        "threads": 1,
        "note": "calibration only: solver/bench_minimal.py, from the warm verlet state",
    }
    if start_steps:
        record["start_steps"] = int(start_steps)
        record["us_per_step_start"] = min(timed(start_steps)[0]) / start_steps * 1e6
    return record


# -- compile time ---------------------------------------------------------------------------
_PROBE = (
    "import sys, time, json\n"
    "t0 = time.perf_counter()\n"
    "from solver.bench import compile_probe\n"
    "print('PROBE ' + json.dumps(compile_probe(sys.argv[1], sys.argv[2], t0)))\n"
)


def compile_probe(name, csv_path, t0):
    """In a fresh interpreter: seconds from before the import of solver to the end of the
    first ``advance(1)`` of configuration ``name`` (called by ``compile_seconds``)."""
    import_done = time.perf_counter()
    x, y, r = read_particles_csv(csv_path)
    with tempfile.TemporaryDirectory(prefix="biaxdem-bench-") as tmp:
        store = write_store(Path(tmp) / "particles.zarr", x, y, r)
        sim = start_simulation(make_scene(name, store, BOX))
        started = time.perf_counter()
        sim.advance(1)
        end = time.perf_counter()
    return {
        "seconds": end - t0,
        "import_seconds": import_done - t0,
        "start_seconds": started - import_done,
        "advance1_seconds": end - started,
    }


def compile_seconds(name, csv_path):
    """(cold, cached) probe results: a fresh NUMBA_CACHE_DIR, then the same one again."""
    results = []
    with tempfile.TemporaryDirectory(prefix="biaxdem-numba-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            out = subprocess.run(
                [sys.executable, "-c", _PROBE, name, str(csv_path)],
                env=env,
                capture_output=True,
                text=True,
                check=False,
            )
            lines = [ln for ln in out.stdout.splitlines() if ln.startswith("PROBE ")]
            if out.returncode != 0 or not lines:
                raise RuntimeError(f"compile probe for {name} failed:\n{out.stderr[-3000:]}")
            results.append(json.loads(lines[-1][6:]))
    return results


# -- the benchmark --------------------------------------------------------------------------
def scaling_steps(n, steps, quick):
    budget = QUICK_BUDGET if quick else FULL_BUDGET
    return int(min(steps, max(MIN_SCALING_STEPS, budget // n)))


def parse_sizes(text):
    if text is None or text.strip().lower() in ("", "none", "0"):
        return []
    sizes = []
    for part in text.split(","):
        value = float(part)
        if not (value >= 1 and value == int(value)):
            raise argparse.ArgumentTypeError(f"--sizes: {part!r} is not a positive integer")
        sizes.append(int(value))
    return sizes


def run_benchmark(args, log):
    x, y, r, box, source, note = load_reference(args.particles)
    if note:
        log(f"note: {note}")
    records = []
    with tempfile.TemporaryDirectory(prefix="biaxdem-bench-") as tmp:
        tmp = Path(tmp)
        csv_path = tmp / REFERENCE_NAME
        write_particles_csv(csv_path, x, y, r)
        ref_store = write_store(tmp / "reference.zarr", x, y, r)
        common = {
            "particles_source": source,
            "note": note,
            "warmup_steps": int(args.warmup),
        }
        compiled = {}
        if not args.skip_compile:
            probes = [name if name in COMPILED else "verlet" for name in args.configs]
            if args.sizes:
                probes.append("verlet")
            for probe in dict.fromkeys(probes):
                log(f"compile time ({probe}): two fresh interpreters ...")
                compiled[probe] = compile_seconds(probe, csv_path)
        reference_warm = {}
        warm = {}
        for name in args.configs:
            dense = CONFIGS[name][2]
            extra = dict(common)
            if dense:
                sim = start_simulation(
                    make_scene(
                        name,
                        ref_store,
                        box,
                        speed=DENSE_SPEED,
                        displacement=args.dense_displacement,
                    )
                )
                log(
                    f"{name}: compressing at {DENSE_SPEED} m/s to u = "
                    f"{args.dense_displacement * 1e3:g} mm ..."
                )
                extra["preparation_steps"] = compress(sim, args.dense_displacement, DENSE_SPEED)
                extra["preparation"] = (
                    f"four walls at {DENSE_SPEED} m/s inward to u = "
                    f"{args.dense_displacement * 1e3:g} mm, then held"
                )
            else:
                sim = start_simulation(make_scene(name, ref_store, box))
            sim.advance(args.warmup)
            if name == "verlet":
                reference_warm[args.warmup] = sim
            probe = name if name in COMPILED else "verlet"
            if probe in compiled:
                cold, cached = compiled[probe]
                extra["compile_seconds_cold"] = cold["seconds"]
                extra["compile_seconds_cached"] = cached["seconds"]
                extra["compile_detail_cold"] = cold
                extra["compile_detail_cached"] = cached
                if probe != name:
                    extra["compile_measured_on"] = probe
            warm[name] = (sim, extra)
        if warm:
            log(f"timing {', '.join(warm)}: {args.repeats} interleaved rounds ...")
        load_before = load_average()
        timed = time_interleaved(
            {name: (sim, args.steps) for name, (sim, _) in warm.items()}, args.repeats
        )
        # the loose configurations also over the first steps of the window, before the
        # contacts that the walls set off have built up (the loose starting state itself)
        loose = [name for name in warm if not CONFIGS[name][2]]
        start = {}
        if args.start_steps and loose:
            log(f"timing {', '.join(loose)} over the first {args.start_steps} steps ...")
            start = time_interleaved(
                {name: (warm[name][0], args.start_steps) for name in loose}, args.repeats
            )
        for name, (sim, extra) in warm.items():
            record = make_record(name, sim, args.steps, *timed[name], extra, load_before)
            if name in start:
                record["start_steps"] = int(args.start_steps)
                record["us_per_step_start"] = min(start[name][0]) / args.start_steps * 1e6
            records.append(record)
            log(format_record(record))
        if "verlet" in warm and not args.no_calibration:
            log("calibration: the minimal kernel of solver/bench_minimal.py on the same run ...")
            records.append(
                minimal_record(warm["verlet"][0], args.steps, args.repeats, args.start_steps)
            )
            log(format_record(records[-1]))
        by_name = {rec["name"]: rec for rec in records}
        if "verlet" in by_name:
            v = by_name["verlet"]
            v["target_us_per_step"] = TARGETS["verlet_us_per_step"]
            v["target_met"] = bool(v["us_per_step"] <= TARGETS["verlet_us_per_step"])
            if "us_per_step_start" in v:
                v["target_met_start"] = bool(
                    v["us_per_step_start"] <= TARGETS["verlet_us_per_step"]
                )
            for other in records:
                if other is not v:
                    other["ratio_to_verlet_per_step"] = other["us_per_step"] / v["us_per_step"]
            if "gear5" in by_name:
                g = by_name["gear5"]
                g["target_ratio_to_verlet"] = TARGETS["gear5_over_verlet"]
                g["target_met"] = bool(
                    g["ratio_to_verlet_per_step"] <= TARGETS["gear5_over_verlet"]
                )
                if "us_per_step_start" in g and "us_per_step_start" in v:
                    g["ratio_to_verlet_start"] = g["us_per_step_start"] / v["us_per_step_start"]
        if "verlet-dense" in by_name:
            d = by_name["verlet-dense"]
            d["target_ns_per_contact"] = TARGETS["dense_ns_per_contact"]
            d["target_met"] = bool(
                d["ns_per_contact"] is not None
                and d["ns_per_contact"] <= TARGETS["dense_ns_per_contact"]
            )
        if "verlet-frictionless-walls-only" in by_name and "verlet" in by_name:
            f = by_name["verlet-frictionless-walls-only"]
            f["cheaper_than_verlet"] = bool(f["us_per_step"] < by_name["verlet"]["us_per_step"])

        # the parallel path at the reference size: does it pay there?
        if args.threads > 1 and "verlet" in warm:
            v_sim = warm["verlet"][0]
            log(f"verlet on {args.threads} threads (the parallel path) ...")
            timed = time_interleaved(
                {
                    "serial": (v_sim, args.steps),
                    "threads": (with_threads(v_sim, args.threads), args.steps),
                },
                args.repeats,
            )
            records.append(
                threads_record(
                    f"verlet-threads{args.threads}",
                    args.threads,
                    v_sim,
                    args.steps,
                    timed,
                    common,
                    by_name["verlet"],
                )
            )
            log(format_record(records[-1]))

        # scaling: tiled specimens, each against the reference timed over the same window
        # (same steps after the same warm-up, in interleaved rounds)
        for n in args.sizes:
            steps = scaling_steps(n, args.steps, args.quick)
            warmup = min(args.warmup, steps)
            log(f"N = {n}: tiling, {steps} steps after {warmup} warm-up steps ...")
            tx, ty, tr, tbox = tile(x, y, r, box, n)
            store = write_store(tmp / f"tiled-{n}.zarr", tx, ty, tr)
            sim = start_simulation(make_scene("verlet", store, tbox))
            sim.advance(warmup)
            extra = dict(common, warmup_steps=warmup, box=tbox)
            if "verlet" in compiled:
                extra["compile_seconds_cold"] = compiled["verlet"][0]["seconds"]
                extra["compile_seconds_cached"] = compiled["verlet"][1]["seconds"]
                extra["compile_measured_on"] = "verlet"
            if warmup not in reference_warm:
                ref = start_simulation(make_scene("verlet", ref_store, box))
                ref.advance(warmup)
                reference_warm[warmup] = ref
            load_before = load_average()
            runs = {"base": (reference_warm[warmup], steps), "big": (sim, steps)}
            if args.threads > 1:
                runs["threads"] = (with_threads(sim, args.threads), steps)
            timed = time_interleaved(runs, args.repeats)
            record = make_record(f"verlet-N{n}", sim, steps, *timed["big"], extra, load_before)
            base = make_record("verlet", reference_warm[warmup], steps, *timed["base"])
            threaded = None
            if args.threads > 1:
                threaded = threads_record(
                    f"verlet-N{n}-threads{args.threads}",
                    args.threads,
                    sim,
                    steps,
                    {"serial": timed["big"], "threads": timed["threads"]},
                    extra,
                    record,
                )
                threaded["baseline_ns_per_particle_step"] = base["ns_per_particle_step"]
                threaded["cost_ratio_to_2658"] = (
                    threaded["ns_per_particle_step"] / base["ns_per_particle_step"]
                )
                threaded["target_cost_ratio"] = TARGETS["scaling_ratio_1e6"]
                threaded["target_met"] = bool(
                    threaded["cost_ratio_to_2658"] <= TARGETS["scaling_ratio_1e6"]
                )
                # the targets are single-thread ones: this record says how far the
                # parallel path gets, it does not replace the serial verdict
                threaded["target_note"] = f"{args.threads} threads; the target is single-thread"
            del sim
            record["baseline_steps"] = base["steps"]
            record["baseline_warmup_steps"] = warmup
            record["baseline_ns_per_particle_step"] = base["ns_per_particle_step"]
            record["baseline_us_per_step_all"] = base["us_per_step_all"]
            record["baseline_cpu_ns_per_particle_step"] = (
                base["cpu_us_per_step"] * 1e3 / base["particles"]
            )
            record["cpu_cost_ratio_to_2658"] = (
                record["cpu_us_per_step"] * 1e3 / record["particles"]
            ) / record["baseline_cpu_ns_per_particle_step"]
            record["baseline_contacts_per_particle"] = base["contacts_per_step"] / base["particles"]
            record["contacts_per_particle"] = record["contacts_per_step"] / record["particles"]
            record["cost_ratio_to_2658"] = (
                record["ns_per_particle_step"] / base["ns_per_particle_step"]
            )
            record["target_cost_ratio"] = TARGETS["scaling_ratio_1e6"]
            record["target_met"] = bool(
                record["cost_ratio_to_2658"] <= TARGETS["scaling_ratio_1e6"]
            )
            records.append(record)
            log(format_record(record))
            if threaded is not None:
                records.append(threaded)
                log(format_record(threaded))
    return records


def with_threads(sim, threads):
    """A copy of the warm simulation ``sim`` that runs the parallel path on ``threads``."""
    copied = copy.deepcopy(sim)
    copied.threads = int(threads)
    copied.scene["threads"] = int(threads)
    return copied


def threads_record(name, threads, sim, steps, timed, extra, serial):
    """The record of the parallel path (``timed["threads"]``), with its speed-up over the
    serial path timed in the same rounds (``timed["serial"]``), by wall time. The CPU-time
    fields count this thread only and mean nothing here. The contacts are those of the
    serial record ``serial`` of the same run (the paths differ by round-off only), not
    counted in a second replay."""
    contact_sample = (
        (
            serial["contacts_per_step"],
            serial["neighbour_pairs_per_step"],
            serial["wall_contacts_per_step"],
        ),
        serial["contact_samples"],
    )
    record = make_record(name, sim, steps, *timed["threads"], extra, None, contact_sample)
    record["threads"] = int(threads)
    serial_best = min(timed["serial"][0])
    record["serial_us_per_step"] = serial_best / steps * 1e6
    record["speedup_over_serial"] = serial_best / min(timed["threads"][0])
    return record


def format_record(rec):
    def num(value, fmt):
        return "n/a" if value is None else format(value, fmt)

    text = (
        f"{rec['name']:<32} {rec['integrator']:<6} N={rec['particles']:<8d} "
        f"steps={rec['steps']:<6d} {rec['us_per_step']:9.2f} us/step "
        f"(median {rec['us_per_step_median']:.2f}, CPU {rec['cpu_us_per_step']:.2f}) "
        f"{rec['particle_steps_per_second']:.3e} particle-steps/s "
        f"{rec['ns_per_particle_step']:.2f} ns/particle-step "
        f"contacts/step {rec['contacts_per_step']:.0f} "
        f"(pairs {rec['neighbour_pairs_per_step']:.0f}) "
        f"{num(rec['ns_per_contact'], '.1f')} ns/contact "
        f"compile cold {num(rec['compile_seconds_cold'], '.2f')} s "
        f"cached {num(rec['compile_seconds_cached'], '.2f')} s"
    )
    if "speedup_over_serial" in rec:
        text += (
            f" {rec['threads']} threads: {rec['speedup_over_serial']:.2f} x the serial path "
            f"({rec['serial_us_per_step']:.2f} us/step)"
        )
    if "cost_ratio_to_2658" in rec:
        text += f" ratio to 2658 {rec['cost_ratio_to_2658']:.2f} "
        if "cpu_cost_ratio_to_2658" in rec:
            text += f"(CPU time {rec['cpu_cost_ratio_to_2658']:.2f}) "
        text += f"(2658 over the same window: {rec['baseline_ns_per_particle_step']:.2f} ns)"
    return text


def summary_lines(records):
    by_name = {rec["name"]: rec for rec in records}
    lines = []

    def verdict(ok):
        return "met" if ok else "NOT met"

    if "verlet" in by_name:
        v = by_name["verlet"]
        if "us_per_step_start" in v:
            lines.append(
                f"target Verlet <= 30 us/step in the loose starting state (first "
                f"{v['start_steps']} steps): {v['us_per_step_start']:.2f} us/step, "
                f"{verdict(v['target_met_start'])}"
            )
        lines.append(
            f"target Verlet <= 30 us/step over the whole window ({v['steps']} steps, the "
            f"contacts build up): {v['us_per_step']:.2f} us/step, {verdict(v['target_met'])}"
        )
    if "gear5" in by_name and "ratio_to_verlet_per_step" in by_name["gear5"]:
        g = by_name["gear5"]
        lines.append(
            f"target Gear-5 <= 1.4 x Verlet: {g['ratio_to_verlet_per_step']:.2f} x, "
            f"{verdict(g['target_met'])}"
            + (
                f" (first {g['start_steps']} steps: {g['ratio_to_verlet_start']:.2f} x)"
                if "ratio_to_verlet_start" in g
                else ""
            )
        )
    if "minimal-kernel" in by_name and "verlet" in by_name:
        m = by_name["minimal-kernel"]
        v = by_name["verlet"]
        text = (
            f"calibration: the minimal kernel takes {m['us_per_step']:.2f} us/step over the "
            f"window; biaxdem's Verlet step is {v['us_per_step'] / m['us_per_step']:.2f} x that"
        )
        if "us_per_step_start" in m and "us_per_step_start" in v:
            text += (
                f" (first {m['start_steps']} steps: {m['us_per_step_start']:.2f} us/step, "
                f"{v['us_per_step_start'] / m['us_per_step_start']:.2f} x)"
            )
        lines.append(text)
    if "verlet-dense" in by_name and by_name["verlet-dense"]["ns_per_contact"] is not None:
        d = by_name["verlet-dense"]
        lines.append(
            f"target <= 20 ns/contact (dense, {100 * d['contact_fraction_of_pairs']:.0f}% of "
            f"pairs in contact): {d['ns_per_contact']:.1f} ns, {verdict(d['target_met'])}"
        )
    if "verlet-frictionless-walls-only" in by_name and "verlet" in by_name:
        f = by_name["verlet-frictionless-walls-only"]
        lines.append(
            f"frictionless scene per step: {f['ratio_to_verlet_per_step']:.2f} x Verlet "
            f"({'cheaper' if f['cheaper_than_verlet'] else 'NOT cheaper'})"
        )
    for rec in records:
        threads = rec.get("threads", 1)
        on = f" on {threads} threads" if threads > 1 else ""
        if "cost_ratio_to_2658" in rec:
            lines.append(
                f"N = {rec['particles']}{on}: {rec['ns_per_particle_step']:.2f} "
                f"ns/particle-step, {rec['cost_ratio_to_2658']:.2f} x the 2658 case (1 thread)"
                + (
                    f" (target <= 1.5 at 1e6, single-thread: {verdict(rec['target_met'])})"
                    if rec["particles"] >= 1_000_000 and threads == 1
                    else ""
                )
                + (
                    f" ({rec['speedup_over_serial']:.2f} x its serial run)"
                    if "speedup_over_serial" in rec
                    else ""
                )
            )
        elif "speedup_over_serial" in rec:
            lines.append(
                f"N = {rec['particles']}{on}: {rec['us_per_step']:.2f} us/step, "
                f"{rec['speedup_over_serial']:.2f} x the serial path (threads pay: "
                f"{'yes' if rec['speedup_over_serial'] > 1.0 else 'no'})"
            )
    return lines


# -- per-kernel profile ---------------------------------------------------------------------
def _profile_loops():
    """njit loops calling each kernel ``reps`` times (not cached: they must follow kernel
    edits, which numba's cache of this module would not notice)."""
    from numba import njit, prange

    from .kernels.forces import pair_forces, wall_forces
    from .kernels.integrators import (
        gear_correct,
        gear_correct_predict,
        gear_predict,
        verlet_correct,
        verlet_correct_predict,
        verlet_predict,
    )
    from .kernels.neighbours import drift_check
    from .kernels.step import _walls_drifted, evaluate_forces
    from .kernels.walls import move_walls, wall_work_end

    @njit
    def verlet_predict_loop(reps, p, dt):
        for _ in range(reps):
            verlet_predict(p.position, p.velocity, p.acceleration, p.eval_velocity, dt)

    @njit
    def verlet_correct_loop(reps, p, dt):
        for _ in range(reps):
            verlet_correct(p.velocity, p.acceleration, p.force, p.inverse_mass, dt)

    @njit
    def verlet_correct_predict_loop(reps, p, dt):
        for _ in range(reps):
            verlet_correct_predict(
                p.position, p.velocity, p.eval_velocity, p.force, p.inverse_mass, dt, 0,
                p.position.shape[0],
            )  # fmt: skip

    @njit
    def gear_correct_predict_loop(reps, p, dt, alpha0):
        for _ in range(reps):
            gear_correct_predict(
                p.gear, p.position, p.eval_velocity, p.step_velocity, p.force, p.inverse_mass,
                dt, alpha0, 0, p.position.shape[0],
            )  # fmt: skip

    @njit
    def gear_predict_loop(reps, p, dt):
        for _ in range(reps):
            gear_predict(p.gear, p.position, p.eval_velocity, p.step_velocity, dt)

    @njit
    def gear_correct_loop(reps, p, dt, alpha0):
        for _ in range(reps):
            gear_correct(p.gear, p.position, p.velocity, p.force, p.inverse_mass, dt, alpha0)

    @njit
    def move_walls_loop(reps, walls, p, membranes, pressure, kn, r_m, dt):
        for _ in range(reps):
            move_walls(walls, p, membranes, pressure, kn, r_m, dt)

    @njit
    def drift_check_loop(reps, p, walls, nb, limit2, limit):
        found = 0
        for _ in range(reps):
            found += drift_check(p.position, p.reference_position, limit2, 0, p.position.shape[0])
            found += _walls_drifted(walls, nb.wall_reference, limit)
        return found

    @njit
    def evaluate_forces_loop(reps, p, nb, walls, membranes, material, control, pressure, sv):
        for _ in range(reps):
            # as in the step: the fused corrector-predictor pass has zeroed the forces
            evaluate_forces(p, nb, walls, membranes, material, control, pressure, sv, True)

    # the loops use what the kernels return: a loop that dropped it would let the compiler
    # drop the dissipation and overlap bookkeeping inside the (inlined) kernel as well
    @njit
    def pair_forces_loop(reps, p, nb, material, dt, sv):
        total = 0.0
        for _ in range(reps):
            lost, worst, _ = pair_forces(p, nb, material, dt, sv, 0, p.position.shape[0])
            total += lost + worst
        return total

    @njit
    def pair_forces_unused_loop(reps, p, nb, material, dt, sv):
        for _ in range(reps):
            pair_forces(p, nb, material, dt, sv, 0, p.position.shape[0])

    @njit
    def wall_forces_loop(reps, p, walls, nb, material, dt, sv):
        total = 0.0
        for _ in range(reps):
            lost, worst, _ = wall_forces(
                p, walls, nb.wall_candidate, nb.wall_candidate_start, material, dt, sv
            )
            total += lost + worst + wall_work_end(walls, dt)
        return total

    @njit
    def composed_forces_loop(reps, p, walls, nb, material, dt, sv):
        # the work of evaluate_forces for these scenes, called from a small loop
        total = 0.0
        for _ in range(reps):
            p.force.reshape(-1)[:] = 0.0
            lost, worst, _ = pair_forces(p, nb, material, dt, sv, 0, p.position.shape[0])
            lost_w, worst_w, _ = wall_forces(
                p, walls, nb.wall_candidate, nb.wall_candidate_start, material, dt, sv
            )
            total += lost + lost_w + max(worst, worst_w) + wall_work_end(walls, dt)
        return total

    @njit
    def zero_forces_loop(reps, p):
        for _ in range(reps):
            p.force.reshape(-1)[:] = 0.0

    def pair_normal(position, radius, start, neighbour, kn, out, i):
        total = 0.0
        for b in range(start[i], start[i + 1]):
            j = neighbour[b]
            dx = position[i, 0] - position[j, 0]
            dy = position[i, 1] - position[j, 1]
            reach = radius[i] + radius[j]
            d2 = dx * dx + dy * dy
            fn = kn * (reach - math.sqrt(d2)) if d2 < reach * reach else 0.0
            out[b] = fn
            total += fn
        return total

    row = njit(inline="always")(pair_normal)

    @njit
    def normal_serial(reps, position, radius, start, neighbour, kn, out):
        for _ in range(reps):
            for i in range(position.shape[0]):
                row(position, radius, start, neighbour, kn, out, i)

    @njit(parallel=True)
    def normal_parallel(reps, position, radius, start, neighbour, kn, out):
        for _ in range(reps):
            for i in prange(position.shape[0]):
                row(position, radius, start, neighbour, kn, out, i)

    @njit
    def drift_serial(reps, position, velocity, dt):
        for _ in range(reps):
            for i in range(position.shape[0]):
                for k in range(3):
                    position[i, k] += dt * velocity[i, k]

    @njit(parallel=True)
    def drift_parallel(reps, position, velocity, dt):
        for _ in range(reps):
            for i in prange(position.shape[0]):
                for k in range(3):
                    position[i, k] += dt * velocity[i, k]

    return {
        "drift_serial": drift_serial,
        "drift_parallel": drift_parallel,
        "verlet_predict": verlet_predict_loop,
        "verlet_correct_predict": verlet_correct_predict_loop,
        "gear_correct_predict": gear_correct_predict_loop,
        "verlet_correct": verlet_correct_loop,
        "gear_predict": gear_predict_loop,
        "gear_correct": gear_correct_loop,
        "move_walls": move_walls_loop,
        "drift_check": drift_check_loop,
        "evaluate_forces": evaluate_forces_loop,
        "pair_forces": pair_forces_loop,
        "wall_forces": wall_forces_loop,
        "zero_forces": zero_forces_loop,
        "composed_forces": composed_forces_loop,
        "pair_forces_unused": pair_forces_unused_loop,
        "normal_serial": normal_serial,
        "normal_parallel": normal_parallel,
    }


def _best_per_call(fn, args_factory, reps, repeats=5, clock=time.thread_time):
    """Best over ``repeats`` of seconds per call of ``fn(reps, *args)`` on fresh copies, by
    ``clock``: this thread's CPU time by default (a loaded machine's descheduling left out),
    wall time (perf_counter) for the threaded loops, whose work is on other threads too."""
    fn(1, *args_factory())  # compile
    best = math.inf
    for _ in range(repeats):
        args = args_factory()
        t0 = clock()
        fn(reps, *args)
        best = min(best, (clock() - t0) / reps)
    return best


def kernel_profile(state_name, sim, gear_sim, loops, reps, step_us, rebuilds_per_step):
    """Rows (kernel, us per call, calls per step, us per step, share of the measured step)."""
    dt = sim.dt

    def fresh(s=sim):
        return copy.deepcopy(s)

    def parts(s):
        return s.particles, s.neighbours, s.walls, s.membranes, s.material, s._control()

    rows = []

    def add(kernel, us_call, calls=1.0, note="", summed=True):
        us = us_call * calls
        rows.append(
            {
                "state": state_name,
                "kernel": kernel,
                "us_per_call": us_call,
                "calls_per_step": calls,
                "us_per_step": us,
                "share_of_step": us / step_us if step_us else None,
                "in_sum": summed,
                "note": note,
            }
        )

    def per_call(name, make):
        return 1e6 * _best_per_call(loops[name], make, reps)

    add(
        "verlet_correct_predict (corrector + next predictor)",
        per_call("verlet_correct_predict", lambda: (fresh().particles, dt)),
        1.0,
        "one pass, as in every step but the last of an advance call",
    )
    add(
        "  for comparison: verlet_predict",
        per_call("verlet_predict", lambda: (fresh().particles, dt)),
        1.0,
        "the separate passes: first and last step of an advance call",
        summed=False,
    )
    add(
        "move_walls",
        per_call(
            "move_walls",
            lambda: (
                lambda s: (
                    s.walls,
                    s.particles,
                    s.membranes,
                    0.0,
                    s.material.normal_stiffness,
                    s.material.membrane_radius,
                    dt,
                )
            )(fresh()),
        ),
    )
    add(
        "drift_check + _walls_drifted",
        per_call(
            "drift_check",
            lambda: (
                lambda s: (
                    s.particles,
                    s.walls,
                    s.neighbours,
                    0.25 * s.skin * s.skin,
                    0.5 * s.skin,
                )
            )(fresh()),
        ),
    )
    evaluate = per_call(
        "evaluate_forces",
        lambda: (lambda s: (*parts(s)[:6], s._pressure_now(), s.particles.velocity))(fresh()),
    )
    pair = per_call(
        "pair_forces",
        lambda: (lambda s: (s.particles, s.neighbours, s.material, dt, s.particles.velocity))(
            fresh()
        ),
    )
    wall = per_call(
        "wall_forces",
        lambda: (
            lambda s: (s.particles, s.walls, s.neighbours, s.material, dt, s.particles.velocity)
        )(fresh()),
    )
    zero = per_call("zero_forces", lambda: (fresh().particles,))
    composed = per_call(
        "composed_forces",
        lambda: (
            lambda s: (s.particles, s.walls, s.neighbours, s.material, dt, s.particles.velocity)
        )(fresh()),
    )
    unused = per_call(
        "pair_forces_unused",
        lambda: (lambda s: (s.particles, s.neighbours, s.material, dt, s.particles.velocity))(
            fresh()
        ),
    )
    add("evaluate_forces (total of the next three)", evaluate, 1.0, "", summed=False)
    add("  pair_forces", pair)
    add("  wall_forces + wall_work_end", wall)
    add("  the rest of evaluate_forces", max(evaluate - pair - wall, 0.0), 1.0,
        f"evaluate_forces - pair - wall; a zeroing pass (now in the fused corrector) would "
        f"cost {zero:.2f} us")  # fmt: skip
    frictionless = per_call(
        "pair_forces",
        lambda: (
            lambda s: (
                s.particles,
                s.neighbours,
                s.material._replace(friction_particle_particle=0.0),
                dt,
                s.particles.velocity,
            )
        )(fresh()),
    )
    add(
        "  for comparison: verlet_correct",
        per_call("verlet_correct", lambda: (fresh().particles, dt)),
        summed=False,
    )
    rebuild_s = _rebuild_seconds(sim)
    add(
        "neighbour rebuild (run._rebuild)",
        rebuild_s * 1e6,
        rebuilds_per_step,
        f"{rebuild_s * 1e3:.2f} ms per rebuild, {rebuilds_per_step * 1e4:.2f} per 10^4 steps",
    )
    summed = sum(r["us_per_step"] for r in rows if r["in_sum"])
    add(
        "step loop, Python calls and the rest",
        max(step_us - summed, 0.0),
        1.0,
        "measured step - sum of the above",
    )
    extra = {
        "composed_forces_us": composed,
        "pair_forces_results_unused_us": unused,
        "evaluate_forces_us": evaluate,
        "pair_forces_frictionless_us": frictionless,
        "pair_forces_us": pair,
        "zero_forces_us": zero,
    }
    if gear_sim is not None:
        extra["gear_predict_us"] = per_call(
            "gear_predict", lambda: (copy.deepcopy(gear_sim).particles, dt)
        )
        alpha0 = float(gear_sim.scene["integrator"]["alpha0"])
        for name in ("gear_correct", "gear_correct_predict"):
            extra[f"{name}_us"] = per_call(
                name, lambda: (copy.deepcopy(gear_sim).particles, dt, alpha0)
            )
    return rows, extra


def threads_check(sim, loops, reps):
    """Serial vs prange (1 and 2 threads) of two loops shaped like the step's: the
    normal-force part of the pair loop (a gather over the rows of the neighbour list, no
    scatter) and a per-particle pass (the drift of ``verlet_predict``)."""
    import numba

    wall = time.perf_counter
    p = sim.particles
    nb = sim.neighbours
    out = np.zeros(nb.neighbour.shape[0])
    pair_args = (p.position, p.radius, nb.start, nb.neighbour, sim.material.normal_stiffness, out)
    drift_args = (p.position.copy(), p.velocity.copy(), sim.dt)
    result = {
        "pair_serial_us": 1e6
        * _best_per_call(loops["normal_serial"], lambda: pair_args, reps, clock=wall),
        "particle_serial_us": 1e6
        * _best_per_call(loops["drift_serial"], lambda: drift_args, reps, clock=wall),
        "threading_layer": None,
    }
    available = numba.config.NUMBA_NUM_THREADS
    previous = numba.get_num_threads()
    try:
        for k in sorted({1, min(2, available)}):
            numba.set_num_threads(k)
            result[f"pair_prange_{k}_threads_us"] = 1e6 * _best_per_call(
                loops["normal_parallel"], lambda: pair_args, reps, clock=wall
            )
            result[f"particle_prange_{k}_threads_us"] = 1e6 * _best_per_call(
                loops["drift_parallel"], lambda: drift_args, reps, clock=wall
            )
        result["threading_layer"] = numba.threading_layer()
    finally:
        numba.set_num_threads(previous)
    result["available_threads"] = int(available)
    return result


PROFILE_WINDOW = 2000  # steps timed around the profiled state


def run_profile(args, log):
    """Per-kernel times at the reference's loose state (the middle of the benchmark window)
    and its dense state, or with ``--profile-n`` at a tiled specimen's loose state."""
    x, y, r, box, source, note = load_reference(args.particles)
    if note:
        log(f"note: {note}")
    loops = _profile_loops()
    n = args.profile_n or x.size
    out = {"particles_source": source, "note": note, "particles": int(n), "states": []}
    reps = max(3, int(args.reps * x.size / n))
    with tempfile.TemporaryDirectory(prefix="biaxdem-bench-") as tmp:
        store = write_store(Path(tmp) / "reference.zarr", x, y, r)
        states = []
        if n == x.size:
            pbox = box
            pstore = store
            window = args.steps
        else:
            tx, ty, tr, pbox = tile(x, y, r, box, n)
            pstore = write_store(Path(tmp) / "tiled.zarr", tx, ty, tr)
            window = scaling_steps(n, args.steps, quick=True)
        # loose: the middle of the benchmark window, where the contacts are near their mean
        loose = start_simulation(make_scene("verlet", pstore, pbox))
        loose.advance(args.warmup)
        gear = start_simulation(make_scene("gear5", pstore, pbox))
        gear.advance(args.warmup)
        run = benchmark("verlet-window", loose, window, 1)
        loose.advance(window // 2)
        gear.advance(window // 2)
        states.append(("loose", loose, gear, run["rebuilds_per_repeat"] / window))
        if n == x.size:
            dense = start_simulation(
                make_scene("verlet-dense", store, box, DENSE_SPEED, args.dense_displacement)
            )
            log(f"dense state: compressing at {DENSE_SPEED} m/s to u = {args.dense_displacement} m")
            compress(dense, args.dense_displacement, DENSE_SPEED)
            dense.advance(args.warmup)
            run = benchmark("verlet-window", dense, args.steps, 1)
            dense.advance(args.steps // 2)
            states.append(("dense", dense, None, run["rebuilds_per_repeat"] / args.steps))
        for label, sim, gear_sim, rebuilds in states:
            local = min(PROFILE_WINDOW, window)
            record = benchmark(f"verlet-{label}", sim, local, args.repeats)
            # the measured step the kernels are compared with: without rebuilds (those are
            # added at the rate of the whole benchmark window)
            step_us = record["cpu_us_per_step"]
            if record["rebuilds_per_repeat"] == 0:
                rebuild_us = _rebuild_seconds(sim) * 1e6
                step_us += rebuild_us * rebuilds
            rows, extra = kernel_profile(label, sim, gear_sim, loops, reps, step_us, rebuilds)
            state = {
                "state": label,
                "particles": int(sim.n),
                "us_per_step": step_us,
                "timed_steps": local,
                "contacts_per_step": record["contacts_per_step"],
                "neighbour_pairs_per_step": record["neighbour_pairs_per_step"],
                "rebuilds_per_step": rebuilds,
                "rows": rows,
                **extra,
            }
            if gear_sim is not None:
                g = benchmark("gear5-loose", gear_sim, local, args.repeats)
                state["gear5_us_per_step"] = g["cpu_us_per_step"] + (
                    _rebuild_seconds(gear_sim) * 1e6 * rebuilds
                    if g["rebuilds_per_repeat"] == 0
                    else 0.0
                )
            state["threads"] = threads_check(sim, loops, reps)
            out["states"].append(state)
            log(format_profile(state))
    return out


def _rebuild_seconds(sim, repeats=5):
    """Best CPU seconds of one neighbour-list rebuild (``Simulation._rebuild``)."""
    best = math.inf
    for _ in range(repeats):
        s = copy.deepcopy(sim)
        t0 = time.thread_time()
        s._rebuild()
        best = min(best, time.thread_time() - t0)
    return best


def format_profile(state):
    lines = [
        f"\nstate {state['state']}: {state['us_per_step']:.2f} us/step measured (CPU time), "
        f"{state['contacts_per_step']:.0f} contacts of {state['neighbour_pairs_per_step']:.0f} "
        f"pairs, {state['rebuilds_per_step'] * 1e4:.2f} rebuilds per 10^4 steps",
        f"  {'kernel':<48} {'us/call':>9} {'calls':>8} {'us/step':>9} {'share':>7}",
    ]
    for row in state["rows"]:
        share = row["share_of_step"]
        lines.append(
            f"  {row['kernel']:<48} {row['us_per_call']:9.3f} {row['calls_per_step']:8.2g} "
            f"{row['us_per_step']:9.3f} {'' if share is None else f'{100 * share:6.1f}%'}"
            + (f"  ({row['note']})" if row["note"] else "")
        )
    lines.append(
        f"  zeroing + pair_forces + wall_forces + wall_work_end from one small loop: "
        f"{state['composed_forces_us']:.2f} us (evaluate_forces: "
        f"{state['evaluate_forces_us']:.2f} us)"
    )
    lines.append(
        f"  pair_forces with its results unused (the compiler then drops the dissipation and "
        f"overlap bookkeeping): {state['pair_forces_results_unused_us']:.2f} us"
    )
    lines.append(
        f"  pair_forces with mu = 0: {state['pair_forces_frictionless_us']:.2f} us "
        f"(mu = 0.5: {state['pair_forces_us']:.2f} us)"
    )
    if "gear_predict_us" in state:
        lines.append(
            f"  gear_correct_predict {state['gear_correct_predict_us']:.2f} us (separately: "
            f"gear_predict {state['gear_predict_us']:.2f} us, gear_correct "
            f"{state['gear_correct_us']:.2f} us); gear5 step {state['gear5_us_per_step']:.2f} us"
        )
    t = state["threads"]
    for part, label in (("pair", "normal-force pass of the pair loop"), ("particle", "drift")):
        lines.append(
            f"  threads, {label}: serial {t[f'{part}_serial_us']:.2f} us, "
            + ", ".join(
                f"{k.split('_')[2]} thread(s) {v:.2f} us"
                for k, v in t.items()
                if k.startswith(f"{part}_prange")
            )
            + f" (prange, layer {t['threading_layer']})"
        )
    return "\n".join(lines)


# -- command line ---------------------------------------------------------------------------
def machine():
    model = None
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": model, "cpus": os.cpu_count(), "load_average_1min": load_average()}


def code_version():
    """The git commit of the checkout and whether solver/ has uncommitted edits (read-only)."""
    here = Path(__file__).resolve().parent
    info = {"git_commit": None, "solver_modified": None}
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10
        )
        info["git_commit"] = head.stdout.strip() or None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "."],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
        )
        if dirty.returncode == 0:
            info["solver_modified"] = [ln[3:] for ln in dirty.stdout.splitlines()]
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m solver.bench",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--particles",
        help=f"reference CSV (columns x, y, r in m); default ${ENV_VAR} (a file or a directory "
        f"with {REFERENCE_NAME}), else a generated 2658-disk specimen",
    )
    parser.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="timed steps per repeat")
    parser.add_argument("--warmup", type=int, default=DEFAULT_WARMUP, help="untimed steps first")
    parser.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="timed repeats")
    parser.add_argument(
        "--sizes",
        type=parse_sizes,
        default=parse_sizes(DEFAULT_SIZES),
        help="particle counts of the tiled scaling runs, e.g. 1e4,1e5,1e6 ('none': skip)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"fewer steps at large N: N * steps <= {QUICK_BUDGET:.0e} "
        f"(else {FULL_BUDGET:.0e}), at least {MIN_SCALING_STEPS}",
    )
    parser.add_argument(
        "--configs",
        type=lambda s: [c.strip() for c in s.split(",") if c.strip()],
        default=list(CONFIGS),
        help=f"comma-separated subset of {', '.join(CONFIGS)}",
    )
    parser.add_argument(
        "--dense-displacement",
        type=float,
        default=DENSE_DISPLACEMENT,
        help="wall displacement (m) that prepares the dense packing",
    )
    parser.add_argument(
        "--skip-compile", action="store_true", help="do not time the JIT compile (subprocesses)"
    )
    parser.add_argument(
        "--start-steps",
        type=int,
        default=DEFAULT_START_STEPS,
        help="also time the loose configurations over this many first steps of the window, "
        "the loose starting state before the contacts build up (0: no; at most --steps)",
    )
    parser.add_argument(
        "--no-calibration",
        action="store_true",
        help="do not time the minimal calibration kernel (solver/bench_minimal.py) next to verlet",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=2,
        help="also time the reference and the scaling sizes on this many threads (the "
        "parallel path, scene field threads), against the serial path in the same rounds "
        "(1: no)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument(
        "--profile",
        action="store_true",
        help="time the kernels of one step one by one (N = 2658, loose and dense) instead",
    )
    parser.add_argument("--reps", type=int, default=2000, help="kernel calls per --profile timing")
    parser.add_argument(
        "--profile-n",
        type=lambda v: int(float(v)),
        default=None,
        help="--profile a tiled specimen of this many disks (loose state only)",
    )
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    unknown = [c for c in args.configs if c not in CONFIGS]
    if unknown:
        parser.error(f"--configs: unknown {unknown}; choose from {', '.join(CONFIGS)}")
    if args.start_steps < 0:
        parser.error("--start-steps must not be negative")
    args.start_steps = min(args.start_steps, args.steps)
    for name in ("steps", "warmup", "repeats", "reps", "threads"):
        if getattr(args, name) < (0 if name == "warmup" else 1):
            parser.error(f"--{name} must be positive")
    if not args.dense_displacement > 0:
        parser.error("--dense-displacement must be positive")

    def log(text):
        print(text, file=sys.stderr if args.json else sys.stdout, flush=True)

    host = machine()
    host.update(code_version())
    log(
        f"machine: {host['cpu']}, {host['cpus']} CPUs, load {host['load_average_1min']}; "
        f"commit {host['git_commit']}, modified in solver/: {host['solver_modified']}"
    )
    try:
        if args.profile:
            result = run_profile(args, log)
            result["machine"] = host
            if args.json:
                print(json.dumps(result, indent=1))
            return 0
        records = run_benchmark(args, log)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for rec in records:
        rec["machine"] = host
    if args.json:
        print(json.dumps(records, indent=1))
    else:
        print()
        for line in summary_lines(records):
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
