"""Rule accuracy_micro: the closed-form contact tests for every integrator and time step."""

import os
import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log
os.environ.setdefault("NUMBA_NUM_THREADS", str(snakemake.threads))  # noqa: F821

from pipeline.numerics.micro import micro_table  # noqa: E402

table = micro_table(snakemake.params.config)  # noqa: F821
table.to_csv(snakemake.output.table, index=False)  # noqa: F821
print(table.to_string(), flush=True)
