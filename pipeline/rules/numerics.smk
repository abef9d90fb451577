# Numerics of the integrators (docs/numerics.md; library pipeline/numerics.py; config block
# numerics_study): rule `accuracy` (work-precision of Verlet and Gear-5 against closed forms
# and a reference compaction; the recommended time step) and rule `stability` (the stability
# map; fails if any cell blew up without a guard stop).
# Runs: {R}/numerics/...; tables: {R}/tables/accuracy_* and stability_*; figures in the report.
from pipeline import numerics

NUM = f"{R}/numerics"
NUMERICS_INTEGRATORS = "|".join(numerics.INTEGRATORS)


def _numerics_study():
    if "numerics_study" not in config:
        raise ValueError("config has no numerics_study block (see config/config.yaml)")
    return config["numerics_study"]


def _numerics_resource(rule_name, key, default):
    block = config.get("numerics_study", {}).get("resources", {})
    return int(block.get(rule_name, {}).get(key, default))


def _accuracy_seeds():
    return [int(s) for s in _numerics_study()["accuracy"]["macro"]["seeds"]]


def _accuracy_specimen(seed):
    return f"{NUM}/accuracy/specimens/seed{int(seed)}.zarr"


def accuracy_study_config(wildcards=None):
    return numerics.study_config(config, "accuracy")


def stability_study_config(wildcards=None):
    return numerics.study_config(config, "stability")


def accuracy_inputs(wildcards):
    ns = _numerics_study()
    return {
        "micro": f"{NUM}/accuracy/micro.csv",
        "reference": f"{NUM}/accuracy/reference.csv",
        "sweeps": [f"{NUM}/accuracy/sweep/{i}.csv" for i in ns["integrators"]],
        "spread": [f"{NUM}/accuracy/spread/seed{s}.csv" for s in _accuracy_seeds()],
    }


def accuracy_servo_times(wildcards):
    """Servo relaxation times of the config's force-controlled walls (s), for the notes."""
    out = {"servo.time": float(config["servo"]["time"])}
    biaxial = config.get("biaxial", {}).get("servo")
    if biaxial:
        out["biaxial.servo.time"] = float(biaxial["time"])
    return out


def stability_inputs(wildcards):
    cases = numerics.stability_cases(config)
    return [f"{NUM}/stability/{name}.csv" for name in cases]


wildcard_constraints:
    integrator=NUMERICS_INTEGRATORS,
    stability_case=r"[a-z][a-z0-9_]*",


def first_accuracy_specimen(wildcards):
    """The specimen the time-step sweep and the reference run use (the first seed)."""
    return _accuracy_specimen(_accuracy_seeds()[0])


def accuracy_specimen_of_seed(wildcards):
    """The specimen of one seed of the seed-spread runs."""
    return _accuracy_specimen(wildcards.seed)


rule accuracy_specimen:
    output:
        store=directory(f"{NUM}/accuracy/specimens/seed{{seed}}.zarr"),
    log:
        f"{R}/logs/numerics/accuracy_specimen_seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_specimen_seed{{seed}}.tsv"
    params:
        specimen=lambda w: numerics.accuracy_specimen_params(config, int(w.seed)),
    threads: rule_threads("specimen")
    resources:
        mem_mb=rule_mem_mb("specimen"),
        runtime=rule_runtime("specimen"),
    script:
        "../scripts/accuracy_specimen.py"


rule accuracy_micro:
    output:
        table=f"{NUM}/accuracy/micro.csv",
    log:
        f"{R}/logs/numerics/accuracy_micro.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_micro.tsv"
    params:
        config=accuracy_study_config,
    threads: _numerics_resource("accuracy_micro", "threads", 1)
    resources:
        mem_mb=_numerics_resource("accuracy_micro", "mem_mb", 1000),
        runtime=_numerics_resource("accuracy_micro", "runtime", 30),
    script:
        "../scripts/accuracy_micro.py"


rule accuracy_sweep:
    input:
        specimen=first_accuracy_specimen,
    output:
        runs=f"{NUM}/accuracy/sweep/{{integrator}}.csv",
        stores=directory(f"{NUM}/accuracy/sweep/{{integrator}}"),
    log:
        f"{R}/logs/numerics/accuracy_sweep_{{integrator}}.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_sweep_{{integrator}}.tsv"
    params:
        config=accuracy_study_config,
        role="sweep",
    threads: _numerics_resource("accuracy_runs", "threads", 2)
    resources:
        mem_mb=_numerics_resource("accuracy_runs", "mem_mb", 2000),
        runtime=_numerics_resource("accuracy_runs", "runtime", 30),
    script:
        "../scripts/accuracy_runs.py"


rule accuracy_reference:
    input:
        specimen=first_accuracy_specimen,
    output:
        runs=f"{NUM}/accuracy/reference.csv",
        stores=directory(f"{NUM}/accuracy/reference"),
    log:
        f"{R}/logs/numerics/accuracy_reference.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_reference.tsv"
    params:
        config=accuracy_study_config,
        role="reference",
    threads: _numerics_resource("accuracy_runs", "threads", 2)
    resources:
        mem_mb=_numerics_resource("accuracy_runs", "mem_mb", 2000),
        runtime=_numerics_resource("accuracy_runs", "runtime", 30),
    script:
        "../scripts/accuracy_runs.py"


rule accuracy_spread:
    input:
        specimen=accuracy_specimen_of_seed,
    output:
        runs=f"{NUM}/accuracy/spread/seed{{seed}}.csv",
        stores=directory(f"{NUM}/accuracy/spread/seed{{seed}}"),
    log:
        f"{R}/logs/numerics/accuracy_spread_seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_spread_seed{{seed}}.tsv"
    params:
        config=accuracy_study_config,
        role="spread",
    threads: _numerics_resource("accuracy_runs", "threads", 2)
    resources:
        mem_mb=_numerics_resource("accuracy_runs", "mem_mb", 2000),
        runtime=_numerics_resource("accuracy_runs", "runtime", 30),
    script:
        "../scripts/accuracy_runs.py"


rule accuracy:
    input:
        unpack(accuracy_inputs),
    output:
        table=f"{R}/tables/accuracy_work_precision.csv",
        runs=f"{R}/tables/accuracy_runs.csv",
        recommendation=f"{R}/tables/accuracy_recommendation.yaml",
        figure=report(
            f"{R}/figures/accuracy_work_precision.png",
            caption="../report/accuracy_work_precision.rst",
            category="Numerics",
        ),
    log:
        f"{R}/logs/numerics/accuracy.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy.tsv"
    params:
        config=accuracy_study_config,
        servo_times=accuracy_servo_times,
        dpi=figure_dpi,
    threads: _numerics_resource("accuracy", "threads", 1)
    resources:
        mem_mb=_numerics_resource("accuracy", "mem_mb", 2000),
        runtime=_numerics_resource("accuracy", "runtime", 30),
    script:
        "../scripts/accuracy.py"


rule stability_case:
    output:
        cells=f"{NUM}/stability/{{stability_case}}.csv",
        stores=directory(f"{NUM}/stability/{{stability_case}}"),
    log:
        f"{R}/logs/numerics/stability_{{stability_case}}.log",
    benchmark:
        f"{R}/benchmarks/numerics/stability_{{stability_case}}.tsv"
    params:
        config=stability_study_config,
    threads: _numerics_resource("stability_case", "threads", 1)
    resources:
        mem_mb=_numerics_resource("stability_case", "mem_mb", 2000),
        runtime=_numerics_resource("stability_case", "runtime", 30),
    script:
        "../scripts/stability_case.py"


rule stability:
    input:
        cells=stability_inputs,
    output:
        map=f"{R}/tables/stability_map.csv",
        limits=f"{R}/tables/stability_limits.csv",
        check=f"{R}/tables/stability_check.json",
        figure=report(
            f"{R}/figures/stability_map.png",
            caption="../report/stability_map.rst",
            category="Numerics",
        ),
    log:
        f"{R}/logs/numerics/stability.log",
    benchmark:
        f"{R}/benchmarks/numerics/stability.tsv"
    params:
        dpi=figure_dpi,
    threads: _numerics_resource("stability", "threads", 1)
    resources:
        mem_mb=_numerics_resource("stability", "mem_mb", 2000),
        runtime=_numerics_resource("stability", "runtime", 30),
    script:
        "../scripts/stability.py"

