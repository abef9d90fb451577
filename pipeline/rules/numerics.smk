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


rule accuracy_tables:
    input:
        unpack(accuracy_inputs),
    output:
        table=report(
            f"{R}/tables/accuracy_work_precision.csv",
            caption="../report/tables/accuracy_work_precision.rst",
            category="Numerics",
        ),
        runs=report(
            f"{R}/tables/accuracy_runs.csv",
            caption="../report/tables/accuracy_runs.rst",
            category="Numerics",
        ),
        recommendation=f"{R}/tables/accuracy_recommendation.yaml",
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


rule stability_tables:
    input:
        cells=stability_inputs,
    output:
        map=report(
            f"{R}/tables/stability_map.csv",
            caption="../report/tables/stability_map.rst",
            category="Numerics",
        ),
        limits=report(
            f"{R}/tables/stability_limits.csv",
            caption="../report/tables/stability_limits.rst",
            category="Numerics",
        ),
        check=f"{R}/tables/stability_check.json",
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


# The figures, from the cached tables alone (`snakemake figures` redraws them, no solver job).
rule accuracy_figure:
    input:
        table=f"{R}/tables/accuracy_work_precision.csv",
        recommendation=f"{R}/tables/accuracy_recommendation.yaml",
    output:
        figure=report(
            f"{R}/figures/accuracy_work_precision.png",
            caption="../report/accuracy_work_precision.rst",
            category="Numerics",
        ),
    log:
        f"{R}/logs/figures/accuracy_figure.log",
    benchmark:
        f"{R}/benchmarks/figures/accuracy_figure.tsv"
    params:
        dpi=figure_dpi,
    threads: 1
    resources:
        mem_mb=resource("figures", "mem_mb"),
        runtime=resource("figures", "runtime"),
    script:
        "../scripts/numerics_figure.py"


rule stability_figure:
    input:
        map=f"{R}/tables/stability_map.csv",
        limits=f"{R}/tables/stability_limits.csv",
    output:
        figure=report(
            f"{R}/figures/stability_map.png",
            caption="../report/stability_map.rst",
            category="Numerics",
        ),
    log:
        f"{R}/logs/figures/stability_figure.log",
    benchmark:
        f"{R}/benchmarks/figures/stability_figure.tsv"
    params:
        dpi=figure_dpi,
    threads: 1
    resources:
        mem_mb=resource("figures", "mem_mb"),
        runtime=resource("figures", "runtime"),
    script:
        "../scripts/numerics_figure.py"


# Targets: `snakemake accuracy` / `stability` (tables and figure).
rule accuracy:
    input:
        rules.accuracy_tables.output,
        rules.accuracy_figure.output,


rule stability:
    input:
        rules.stability_tables.output,
        rules.stability_figure.output,
