"""Rule envelope_tables: envelope, critical state, fabric and shear bands of the sweep."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.lab.sweep import sweep_tables, write_sweep_tables  # noqa: E402

analysis = snakemake.params.analysis  # noqa: F821
tables = sweep_tables(
    list(snakemake.input.stores),  # noqa: F821
    snakemake.params.settings,  # noqa: F821
    analysis["residual_fraction"],
    analysis["dilatancy_window"],
    threads=snakemake.threads,  # noqa: F821
)
write_sweep_tables(tables, dict(snakemake.output.items()))  # noqa: F821
print(tables["biaxial_envelope"].to_string(), flush=True)
