"""Rule envelope_figures: Mohr circles and envelope, critical state, fabric, strain maps."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.lab.figures import draw_envelope_figures  # noqa: E402

draw_envelope_figures(
    dict(snakemake.input.items()),  # noqa: F821
    dict(snakemake.output.items()),  # noqa: F821
    snakemake.params.settings,  # noqa: F821
    seed=snakemake.params.seed,  # noqa: F821
    dpi=snakemake.params.dpi,  # noqa: F821
    analysis=snakemake.params.analysis,  # noqa: F821
)
