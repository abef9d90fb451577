"""Rule stability: the map, its limits against theory, the figure, and the no-silent-garbage
check over every store (the job fails, naming the cells, if any blew up without a guard)."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.numerics.writers import write_stability  # noqa: E402

write_stability(
    list(snakemake.input.cells),  # noqa: F821
    dict(snakemake.output.items()),  # noqa: F821
    dpi=int(snakemake.params.dpi),  # noqa: F821
)
