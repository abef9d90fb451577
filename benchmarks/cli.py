"""Command line of the benchmark: ``python -m benchmarks`` (docs/benchmark.md)."""

import argparse
import json
import sys

from benchmarks.cases import CONFIGS, DENSE_DISPLACEMENT, ENV_VAR, REFERENCE_NAME
from benchmarks.profile import run_profile
from benchmarks.report import code_version, machine, summary_lines
from benchmarks.timing import FULL_BUDGET, MIN_SCALING_STEPS, QUICK_BUDGET, run_benchmark

DEFAULT_STEPS = 20_000

DEFAULT_WARMUP = 300

DEFAULT_START_STEPS = 500

DEFAULT_REPEATS = 3

DEFAULT_SIZES = "1e4,1e5,1e6"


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


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks",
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
        help="do not time the minimal calibration kernel (benchmarks/minimal.py) next to verlet",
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
