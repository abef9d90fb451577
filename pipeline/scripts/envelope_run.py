"""Rule envelope_run: one test of the pressure sweep on a compacted store."""

import os
import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log
os.environ.setdefault("NUMBA_NUM_THREADS", str(snakemake.threads))  # noqa: F821

from pipeline.lab.sweep import run_envelope_test  # noqa: E402

run_envelope_test(
    snakemake.params.config,  # noqa: F821
    snakemake.wildcards.scenario,  # noqa: F821
    snakemake.input.compacted,  # noqa: F821
    float(snakemake.wildcards.pressure),  # noqa: F821
    snakemake.output.scene,  # noqa: F821
    snakemake.output.store,  # noqa: F821
)
