# Size effect (STUDY section 10): the seed spread of the peak friction angle of the biaxial test
# at the study's N and at size_effect.factor x N (box x sqrt(factor)). Target `size_effect`;
# not part of `all`. Files of the large specimens: results/size/n<N>/...
from pipeline.lab import size as _size

if "size_effect" in config:
    SIZE = config["size_effect"]
    SIZE_CONFIG = _size.scaled_config(config, float(SIZE["factor"]))
    SIZE_R = SIZE_CONFIG["results_dir"]
    SIZE_SEEDS = [int(s) for s in SIZE["seeds"]]

    def _size_case(cfg):
        entry = SIZE["specimen"]
        cases = targets.compaction_cases(cfg, entry["scenario"])
        if "speed" in entry:
            cases = [c for c in cases if c.speed is not None and abs(c.speed - float(entry["speed"])) <= 1e-12]
        if not cases:
            raise ValueError(f"invalid config:\n  size_effect.specimen = {entry}: no such compaction case")
        return cases[0]

    SIZE_CASE = _size_case(config)

    def size_specimen_params(wildcards):
        spec = SIZE_CONFIG["specimen"]
        return {
            "seed": int(wildcards.seed),
            "n": int(spec["n"]),
            "box": dict(spec["box"]),
            "grading": spec.get("grading"),
            "density": float(SIZE_CONFIG["material"]["density"]),
            "thickness": float(SIZE_CONFIG["material"]["thickness"]),
        }

    def size_compaction_scene(wildcards, input):
        case = targets.find_case(SIZE_CONFIG, wildcards.scenario, wildcards.case)
        return scenarios.compaction_scene(
            SIZE_CONFIG, case.scenario, case.speed, int(wildcards.seed), str(input.specimen)
        )

    def size_biaxial_params(wildcards):
        keys = ("material", "membrane", "servo", "numerics", "record", "biaxial")
        return {k: SIZE_CONFIG[k] for k in keys}

    rule size_specimen:
        output:
            store=directory(f"{SIZE_R}/specimens/seed{{seed}}.zarr"),
        log:
            f"{SIZE_R}/logs/specimen/seed{{seed}}.log",
        benchmark:
            f"{SIZE_R}/benchmarks/specimen/seed{{seed}}.tsv"
        params:
            specimen=size_specimen_params,
        threads: rule_threads("specimen")
        resources:
            mem_mb=rule_mem_mb("specimen"),
            runtime=rule_runtime("specimen"),
        script:
            "../scripts/specimen.py"

    rule size_compact:
        input:
            specimen=f"{SIZE_R}/specimens/seed{{seed}}.zarr",
        output:
            store=directory(f"{SIZE_R}/compaction/{{scenario}}/{{case}}/seed{{seed}}.zarr"),
            scene=f"{SIZE_R}/scenes/compaction/{{scenario}}/{{case}}/seed{{seed}}.yaml",
        log:
            f"{SIZE_R}/logs/compaction/{{scenario}}/{{case}}/seed{{seed}}.log",
        benchmark:
            f"{SIZE_R}/benchmarks/compaction/{{scenario}}/{{case}}/seed{{seed}}.tsv"
        params:
            scene=size_compaction_scene,
        threads: rule_threads("compact")
        resources:
            mem_mb=rule_mem_mb("compact"),
            runtime=rule_runtime("compact"),
        script:
            "../scripts/run_scene.py"

    rule size_biaxial_run:
        input:
            compacted=f"{SIZE_R}/compaction/{{scenario}}/{{case}}/seed{{seed}}.zarr",
        output:
            store=directory(f"{SIZE_R}/biaxial/{{scenario}}/{{case}}/seed{{seed}}.zarr"),
            scene=f"{SIZE_R}/scenes/biaxial/{{scenario}}/{{case}}/seed{{seed}}.yaml",
        log:
            f"{SIZE_R}/logs/biaxial/{{scenario}}/{{case}}/seed{{seed}}.log",
        benchmark:
            f"{SIZE_R}/benchmarks/biaxial/{{scenario}}/{{case}}/seed{{seed}}.tsv"
        params:
            config=size_biaxial_params,
        threads: rule_threads("biaxial")
        resources:
            mem_mb=rule_mem_mb("biaxial"),
            runtime=rule_runtime("biaxial"),
        script:
            "../scripts/biaxial_run.py"

    rule size_effect_table:
        input:
            base=[
                targets.biaxial_path(config, SIZE_CASE.scenario, SIZE_CASE.case, s)
                for s in SIZE_SEEDS
            ],
            large=[
                targets.biaxial_path(SIZE_CONFIG, SIZE_CASE.scenario, SIZE_CASE.case, s)
                for s in SIZE_SEEDS
            ],
        output:
            table=f"{R}/tables/size_effect.csv",
        log:
            f"{R}/logs/size_effect.log",
        benchmark:
            f"{R}/benchmarks/size_effect.tsv"
        params:
            sizes=lambda wildcards: [int(config["specimen"]["n"]), int(SIZE_CONFIG["specimen"]["n"])],
            precision=float(SIZE["precision_deg"]),
            analysis=lambda wildcards: dict(config["biaxial"]["analysis"]),
        threads: rule_threads("aggregate")
        resources:
            mem_mb=rule_mem_mb("aggregate"),
            runtime=rule_runtime("aggregate"),
        script:
            "../scripts/size_effect.py"

    rule size_effect:
        input:
            rules.size_effect_table.output,
