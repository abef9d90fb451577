# biaxdem workflow: specimen -> compaction (3 scenarios) -> biaxial test -> tables -> figures.
# Targets and options: README.md. Config: config/config.yaml, validated before any job runs.
from snakemake.utils import validate


configfile: "config/config.yaml"


validate(config, "config/config.schema.yaml")


include: "pipeline/rules/common.smk"
include: "pipeline/rules/specimen.smk"
include: "pipeline/rules/compaction.smk"
include: "pipeline/rules/biaxial.smk"
include: "pipeline/rules/analysis.smk"
include: "pipeline/rules/numerics_helpers.smk"
include: "pipeline/rules/numerics.smk"


rule all:
    default_target: True
    input:
        all_targets(),
        rules.accuracy.output,
        rules.stability.output,


rule study:
    input:
        all_targets(),


# the preparation study (separate target `preparation`; README)
include: "pipeline/rules/preparation.smk"


if PREP.get("default_target"):  # config/preparation.yaml: this study alone by default

    rule preparation_default:
        default_target: True
        input:
            rules.preparation.input,
