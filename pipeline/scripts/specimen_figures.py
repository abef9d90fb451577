"""Rule specimen_figures: Fig 3 (size distribution) and Fig 4 (initial arrangement)."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.figures.study import draw_specimen_figures  # noqa: E402

draw_specimen_figures(
    snakemake.input.store,  # noqa: F821
    snakemake.output.fig03,  # noqa: F821
    snakemake.output.fig04,  # noqa: F821
    snakemake.params.dpi,  # noqa: F821
)
