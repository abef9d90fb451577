"""Rule figures: every figure of STUDY section 5 from the tables and stores."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.figures.study import draw_all  # noqa: E402

draw_all(
    dict(snakemake.input.items()),  # noqa: F821
    dict(snakemake.output.items()),  # noqa: F821
    snakemake.params.figures,  # noqa: F821
)
