# Tables from all run stores (dask) and the figures of STUDY section 5 (seaborn).


rule aggregate:
    input:
        compaction=compaction_stores(),
        biaxial=biaxial_stores(),
    output:
        **table_outputs(),
    log:
        f"{R}/logs/aggregate.log",
    benchmark:
        f"{R}/benchmarks/aggregate.tsv"
    params:
        aggregate=aggregate_params,
    threads: resource("aggregate", "threads")
    resources:
        mem_mb=resource("aggregate", "mem_mb"),
        runtime=resource("aggregate", "runtime"),
    script:
        "../scripts/aggregate.py"


rule study_figures:
    input:
        unpack(figure_inputs),
    output:
        **figure_outputs(),
    log:
        f"{R}/logs/figures/figures.log",
    benchmark:
        f"{R}/benchmarks/figures/figures.tsv"
    params:
        figures=figure_params,
    threads: resource("figures", "threads")
    resources:
        mem_mb=resource("figures", "mem_mb"),
        runtime=resource("figures", "runtime"),
    script:
        "../scripts/figures.py"
