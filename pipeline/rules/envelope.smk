# The biaxial test as a lab (STUDY section 10): a pressure sweep on chosen compacted specimens,
# then the failure envelope, critical state, fabric and shear bands. Target `envelope`; not part
# of `all` (README, "Element tests"). Stores: results/envelope/p{p}/{scenario}/{case}/seed{seed}.zarr
from pipeline.lab import sweep as _sweep

if "envelope" in config:
    ENV = config["envelope"]
    if not any(abs(float(ENV["map_pressure"]) - float(p)) <= 1e-9 for p in ENV["pressures"]):
        raise ValueError(
            f"invalid config:\n  envelope.map_pressure = {ENV['map_pressure']} N/m is not one of "
            f"envelope.pressures {ENV['pressures']}"
        )
    ENV_CASES = _sweep.sweep_cases(config)
    ENV_FIGURES = {
        "biaxial_mohr_envelope.png": "biaxial_mohr_envelope",
        "biaxial_critical_state.png": "biaxial_critical_state",
        "biaxial_fabric_rose.png": "biaxial_fabric_rose",
        "biaxial_fabric_series.png": "biaxial_fabric_series",
    }
    for _c in ENV_CASES:
        ENV_FIGURES[f"biaxial_strain_map_{_c.scenario}_{_c.case}.png"] = "biaxial_strain_map"

    def envelope_scene_config(wildcards):
        keys = ("material", "membrane", "servo", "numerics", "record", "biaxial", "envelope")
        return {k: config[k] for k in keys}

    def envelope_compacted(wildcards):
        targets.find_case(config, wildcards.scenario, wildcards.case)
        return targets.compaction_path(config, wildcards.scenario, wildcards.case, wildcards.seed)

    def envelope_map_stores(wildcards):
        seed = int(config["figures"]["seed"])
        p = float(ENV["map_pressure"])
        return {
            f"{c.scenario}_{c.case}": _sweep.envelope_path(config, p, c.scenario, c.case, seed)
            for c in ENV_CASES
        }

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
            **{name.split(".")[0]: f"{R}/tables/{name}" for name in _sweep.ENVELOPE_TABLES},
        log:
            f"{R}/logs/envelope/tables.log",
        benchmark:
            f"{R}/benchmarks/envelope/tables.tsv"
        params:
            settings=lambda wildcards: dict(ENV),
            analysis=lambda wildcards: dict(config["biaxial"]["analysis"]),
        threads: rule_threads("aggregate")
        resources:
            mem_mb=rule_mem_mb("aggregate"),
            runtime=rule_runtime("aggregate"),
        script:
            "../scripts/envelope_tables.py"

    rule envelope_figures:
        input:
            unpack(envelope_map_stores),
            tests=f"{R}/tables/envelope_tests.csv",
            envelope=f"{R}/tables/biaxial_envelope.csv",
            critical_state=f"{R}/tables/critical_state.csv",
            critical_state_line=f"{R}/tables/critical_state_line.csv",
            fabric=f"{R}/tables/fabric_series.parquet",
            series=f"{R}/tables/envelope_series.parquet",
            bands=f"{R}/tables/shear_bands.csv",
        output:
            **{
                name.rsplit(".", 1)[0]: report(
                    f"{R}/figures/{name}",
                    caption=f"../report/{caption}.rst",
                    category="Element tests",
                )
                for name, caption in ENV_FIGURES.items()
            },
        log:
            f"{R}/logs/envelope/figures.log",
        benchmark:
            f"{R}/benchmarks/envelope/figures.tsv"
        params:
            settings=lambda wildcards: dict(ENV),
            seed=lambda wildcards: int(config["figures"]["seed"]),
            dpi=lambda wildcards: int(config["figures"]["dpi"]),
            analysis=lambda wildcards: dict(config["biaxial"]["analysis"]),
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
