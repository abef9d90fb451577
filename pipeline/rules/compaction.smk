# Compaction: one solver run per scenario, case (wall speed) and seed (STUDY section 4).
# results/compaction/{scenario}/{case}/seed{seed}.zarr, case = v<speed> or p<pressure>.


rule compact:
    input:
        specimen=compaction_input,
    output:
        store=directory(f"{R}/compaction/{{scenario}}/{{case}}/seed{{seed}}.zarr"),
        scene=f"{R}/scenes/compaction/{{scenario}}/{{case}}/seed{{seed}}.yaml",
    log:
        f"{R}/logs/compaction/{{scenario}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/compaction/{{scenario}}/{{case}}/seed{{seed}}.tsv"
    params:
        scene=compaction_scene_params,
    threads: resource("compact", "threads")
    resources:
        mem_mb=resource("compact", "mem_mb"),
        runtime=resource("compact", "runtime"),
    script:
        "../scripts/run_scene.py"


rule walls:
    input:
        compaction_stores("walls"),


rule membrane:
    input:
        compaction_stores("membrane"),


rule combined:
    input:
        compaction_stores("combined"),


rule compaction:
    input:
        compaction_stores(),
