"""Rule preparation_prepare: one recipe to one target density for one seed."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.recipes import prepare_to  # noqa: E402

sm = snakemake  # noqa: F821
prepare_to(
    sm.params.config,
    sm.wildcards.recipe,
    sm.params.target,
    int(sm.wildcards.seed),
    sm.input.specimen,
    sm.params.work,
    sm.output.store,
    sm.output.summary,
)
