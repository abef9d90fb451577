# Numerics of the integrators (docs/numerics.md; library pipeline/numerics/; config block
# numerics_study): rule `accuracy` (work-precision of Verlet and Gear-5 against closed forms
# and a reference compaction; the recommended time step) and rule `stability` (the stability
# map; fails if any cell blew up without a guard stop). Helpers: the numerics section of
# common.smk. Runs: {R}/numerics/...; tables: {R}/tables/accuracy_* and stability_*.


rule accuracy_specimen:
    output:
        store=directory(f"{NUM}/accuracy/specimens/seed{{seed}}.zarr"),
    log:
        f"{R}/logs/numerics/accuracy_specimen_seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/numerics/accuracy_specimen_seed{{seed}}.tsv"
    params:
        specimen=accuracy_specimen_params,
    threads: resource("specimen", "threads")
    resources:
        mem_mb=resource("specimen", "mem_mb"),
        runtime=resource("specimen", "runtime"),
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
    threads: resource("accuracy_micro", "threads")
    resources:
        mem_mb=resource("accuracy_micro", "mem_mb"),
        runtime=resource("accuracy_micro", "runtime"),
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
    threads: resource("accuracy_runs", "threads")
    resources:
        mem_mb=resource("accuracy_runs", "mem_mb"),
        runtime=resource("accuracy_runs", "runtime"),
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
    threads: resource("accuracy_runs", "threads")
    resources:
        mem_mb=resource("accuracy_runs", "mem_mb"),
        runtime=resource("accuracy_runs", "runtime"),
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
    threads: resource("accuracy_runs", "threads")
    resources:
        mem_mb=resource("accuracy_runs", "mem_mb"),
        runtime=resource("accuracy_runs", "runtime"),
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
    threads: resource("accuracy", "threads")
    resources:
        mem_mb=resource("accuracy", "mem_mb"),
        runtime=resource("accuracy", "runtime"),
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
    threads: resource("stability_case", "threads")
    resources:
        mem_mb=resource("stability_case", "mem_mb"),
        runtime=resource("stability_case", "runtime"),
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
    threads: resource("stability", "threads")
    resources:
        mem_mb=resource("stability", "mem_mb"),
        runtime=resource("stability", "runtime"),
    script:
        "../scripts/stability.py"

