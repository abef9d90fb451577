"""Rule accuracy_specimen: one small specimen of the accuracy study (pipeline.numerics.accuracy)."""

import sys

log = open(snakemake.log[0], "w")  # noqa: F821
sys.stderr = sys.stdout = log

from pipeline.runs import make_specimen  # noqa: E402

make_specimen(snakemake.params.specimen, snakemake.output.store)  # noqa: F821
