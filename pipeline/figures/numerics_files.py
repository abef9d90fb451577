"""The numerics study's figures redrawn from the tables its rules cache (rules
``accuracy_figure`` and ``stability_figure``), so that ``snakemake figures`` never reruns a
solver job to draw them."""

from __future__ import annotations

import pandas as pd
import yaml

from pipeline.figures.common import save
from pipeline.figures.numerics import stability_map, work_precision


def draw_work_precision(table: str, recommendation: str, figure: str, dpi: int = 150) -> None:
    """``accuracy_work_precision.png`` from ``tables/accuracy_work_precision.csv`` and the
    recommendation YAML of rule ``accuracy``."""
    with open(recommendation) as fh:
        rec = yaml.safe_load(fh)
    save(work_precision(pd.read_csv(table), rec), figure, dpi=dpi)


def draw_stability_map(cells: str, limits: str, figure: str, dpi: int = 150) -> None:
    """``stability_map.png`` from ``tables/stability_map.csv`` and ``stability_limits.csv``
    of rule ``stability``."""
    save(stability_map(pd.read_csv(cells), pd.read_csv(limits)), figure, dpi=dpi)
