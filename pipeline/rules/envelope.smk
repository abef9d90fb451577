# The biaxial test as a lab (STUDY section 10): a pressure sweep on chosen compacted specimens,
# then the failure envelope, critical state, fabric and shear bands. Target `envelope`; not part
# of `all` (README, "Element tests"). Stores: results/envelope/p{p}/{scenario}/{case}/seed{seed}.zarr
# Functions and checks: lab_common.smk.

if "envelope" in config:

    rule envelope_run:
        input:
            compacted=envelope_compacted,
        output:
            store=directory(f"{R}/envelope/p{{pressure}}/{{scenario}}/{{case}}/seed{{seed}}.zarr"),
            scene=f"{R}/scenes/envelope/p{{pressure}}/{{scenario}}/{{case}}/seed{{seed}}.yaml",
        wildcard_constraints:
            pressure=r"[0-9.e+-]+",
        log:
            f"{R}/logs/envelope/p{{pressure}}/{{scenario}}/{{case}}/seed{{seed}}.log",
        benchmark:
            f"{R}/benchmarks/envelope/p{{pressure}}/{{scenario}}/{{case}}/seed{{seed}}.tsv"
        params:
            config=envelope_scene_config,
        threads: rule_threads("biaxial")
        resources:
            mem_mb=rule_mem_mb("biaxial"),
            runtime=rule_runtime("biaxial"),
        script:
            "../scripts/envelope_run.py"

    rule envelope_tables:
        input:
            stores=_sweep.envelope_stores(config),
        output:
            **envelope_table_outputs(),
        log:
            f"{R}/logs/envelope/tables.log",
        benchmark:
            f"{R}/benchmarks/envelope/tables.tsv"
        params:
            settings=envelope_settings,
            analysis=biaxial_analysis,
        threads: rule_threads("aggregate")
        resources:
            mem_mb=rule_mem_mb("aggregate"),
            runtime=rule_runtime("aggregate"),
        script:
            "../scripts/envelope_tables.py"

    rule envelope_figures:
        input:
            unpack(envelope_map_stores),
            **envelope_table_outputs(),
        output:
            **envelope_figure_outputs(),
        log:
            f"{R}/logs/envelope/figures.log",
        benchmark:
            f"{R}/benchmarks/envelope/figures.tsv"
        params:
            settings=envelope_settings,
            seed=figures_seed,
            dpi=figure_dpi,
            analysis=biaxial_analysis,
        threads: rule_threads("figures")
        resources:
            mem_mb=rule_mem_mb("figures"),
            runtime=rule_runtime("figures"),
        script:
            "../scripts/envelope_figures.py"

    rule envelope:
        input:
            rules.envelope_tables.output,
            rules.envelope_figures.output,
