"""Rule accuracy: work-precision table, figure and the recommended time step."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.numerics.writers import write_accuracy  # noqa: E402

write_accuracy(
    snakemake.params.config,  # noqa: F821
    dict(snakemake.input.items()),  # noqa: F821
    dict(snakemake.output.items()),  # noqa: F821
    dpi=int(snakemake.params.dpi),  # noqa: F821
    servo_times=dict(snakemake.params.servo_times),  # noqa: F821
)
