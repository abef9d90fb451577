"""Rules accuracy_figure and stability_figure: a numerics figure from its cached tables."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.figures.numerics_files import draw_stability_map, draw_work_precision  # noqa: E402

inputs = snakemake.input  # noqa: F821
dpi = int(snakemake.params.dpi)  # noqa: F821
if snakemake.rule == "accuracy_figure":  # noqa: F821
    draw_work_precision(inputs.table, inputs.recommendation, snakemake.output.figure, dpi)  # noqa: F821
else:
    draw_stability_map(inputs.map, inputs.limits, snakemake.output.figure, dpi)  # noqa: F821
