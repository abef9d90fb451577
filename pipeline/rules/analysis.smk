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
    threads: rule_threads("aggregate")
    resources:
        mem_mb=rule_mem_mb("aggregate"),
        runtime=rule_runtime("aggregate"),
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
    threads: rule_threads("figures")
    resources:
        mem_mb=rule_mem_mb("figures"),
        runtime=rule_runtime("figures"),
    script:
        "../scripts/figures.py"
