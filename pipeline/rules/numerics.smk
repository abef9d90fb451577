# Rules of the numerics studies; helpers in numerics_helpers.smk.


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
    threads: _numerics_resource("stability", "threads", 1)
    resources:
        mem_mb=_numerics_resource("stability", "mem_mb", 2000),
        runtime=_numerics_resource("stability", "runtime", 30),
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
        mem_mb=_numerics_resource("accuracy", "mem_mb", 2000),
        runtime=_numerics_resource("accuracy", "runtime", 30),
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
        mem_mb=_numerics_resource("stability", "mem_mb", 2000),
        runtime=_numerics_resource("stability", "runtime", 30),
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
