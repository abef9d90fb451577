# Biaxial test on every compacted specimen: isotropic stage, then shear (STUDY section 4).
# results/biaxial/{scenario}/{case}/seed{seed}.zarr


rule biaxial_run:
    input:
        compacted=biaxial_input,
    output:
        store=directory(f"{R}/biaxial/{{scenario}}/{{case}}/seed{{seed}}.zarr"),
        scene=f"{R}/scenes/biaxial/{{scenario}}/{{case}}/seed{{seed}}.yaml",
    log:
        f"{R}/logs/biaxial/{{scenario}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/biaxial/{{scenario}}/{{case}}/seed{{seed}}.tsv"
    params:
        config=biaxial_config_params,
    threads: resource("biaxial", "threads")
    resources:
        mem_mb=resource("biaxial", "mem_mb"),
        runtime=resource("biaxial", "runtime"),
    script:
        "../scripts/biaxial_run.py"


rule biaxial:
    input:
        biaxial_stores(),
