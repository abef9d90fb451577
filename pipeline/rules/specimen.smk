# Specimen generation: one specimen store per seed (solver.specimen), and Figs 3-4 of it.


rule specimen:
    output:
        store=directory(f"{R}/specimens/seed{{seed}}.zarr"),
    log:
        f"{R}/logs/specimen/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/specimen/seed{{seed}}.tsv"
    params:
        specimen=specimen_params,
    threads: resource("specimen", "threads")
    resources:
        mem_mb=resource("specimen", "mem_mb"),
        runtime=resource("specimen", "runtime"),
    script:
        "../scripts/specimen.py"


rule specimen_figures:
    input:
        store=targets.specimen_path(config, config["figures"]["seed"]),
    output:
        fig03=report(
            targets.figure_path(config, "fig03_size_distribution.png"),
            caption="../report/fig03.rst",
            category="Specimen",
        ),
        fig04=report(
            targets.figure_path(config, "fig04_initial_arrangement.png"),
            caption="../report/fig04.rst",
            category="Specimen",
        ),
    log:
        f"{R}/logs/figures/specimen.log",
    benchmark:
        f"{R}/benchmarks/figures/specimen.tsv"
    params:
        dpi=figure_dpi,
    threads: resource("figures", "threads")
    resources:
        mem_mb=resource("figures", "mem_mb"),
        runtime=resource("figures", "runtime"),
    script:
        "../scripts/specimen_figures.py"
