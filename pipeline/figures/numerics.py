"""Figures of the numerics study (pipeline/numerics/): the work-precision diagram and the
stability map. Drawn from the rules' tables alone."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch
from matplotlib.ticker import NullFormatter

from pipeline.figures.common import new_figure

INTEGRATOR_LABELS = {
    "verlet": "velocity Verlet",
    "gear5_316": "Gear-5, α0 = 3/16",
    "gear5_320": "Gear-5, α0 = 3/20",
}
METRIC_TITLES = {
    "pair_restitution": "two disks: restitution e",
    "pair_duration": "two disks: contact duration",
    "pair_clipped_restitution": "two disks, F_n ≥ 0: restitution",
    "pair_clipped_duration": "two disks, F_n ≥ 0: duration",
    "wall_tangential_velocity": "disk on wall: rebound v_t",
    "wall_spin": "disk on wall: rebound spin",
    "wall_normal_velocity": "disk on wall: rebound v_n",
    "force_curve": "compaction: F_bottom(u), rel. L2",
    "final_force": "compaction: final F_bottom",
    "jamming_area_fraction": "compaction: jamming area fraction",
}
FIGURE_METRICS = (
    "pair_restitution",
    "pair_duration",
    "pair_clipped_restitution",
    "wall_tangential_velocity",
    "wall_spin",
    "force_curve",
    "final_force",
    "jamming_area_fraction",
)
CATEGORY_COLOURS = {
    "stable": "#4daf4a",
    "guard": "#ff7f00",
    "refused": "#bdbdbd",
    "blown_up": "#e41a1c",
    "error": "#984ea3",
}
GUARD_LETTERS = {"overlap": "O", "energy": "E", "non-finite": "N", "other": "?"}


def work_precision(table: pd.DataFrame, recommendation: dict | None = None):
    """Error against the compaction run time, log-log, one line per integrator, one panel
    per metric; the tolerance (dashed), the seed spread (grey band top) and the chaos floor
    (dotted) where they apply; the paper's choice (star) and the recommendation (ring);
    ``time_step: auto`` (label ``auto``) as a cross of its integrator's colour."""
    d = table[table["metric"].isin(FIGURE_METRICS)].copy()
    d = d[(d["error"] > 0) & np.isfinite(d["error"]) & (d["wall_clock_s"] > 0)]
    d["integrator"] = d["integrator"].map(INTEGRATOR_LABELS).fillna(d["integrator"])
    metrics = [m for m in FIGURE_METRICS if m in set(d["metric"])]
    cols = 4
    rows = max(1, math.ceil(len(metrics) / cols))
    fig = new_figure(3.2 * cols, 2.8 * rows + 0.6)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    tol = recommendation.get("tolerance") if recommendation else None
    paper = (recommendation or {}).get("paper") or {}
    rec = (recommendation or {}).get("recommended") or {}
    order = [INTEGRATOR_LABELS.get(i, i) for i in INTEGRATOR_LABELS]
    order = [o for o in order if o in set(d["integrator"])]
    for ax, metric in zip(axes, metrics, strict=False):
        m = d[d["metric"] == metric].sort_values("time_step", ascending=False)
        # time_step: auto is drawn as a cross of its integrator's colour, off the lines
        auto = m[m["time_step_label"] == "auto"]
        m = m[m["time_step_label"] != "auto"]
        sns.lineplot(
            data=m,
            x="wall_clock_s",
            y="error",
            hue="integrator",
            hue_order=order,
            style="integrator",
            style_order=order,
            markers=True,
            dashes=False,
            sort=False,
            estimator=None,
            ax=ax,
            legend=ax is axes[0],
        )
        palette = dict(zip(order, sns.color_palette(n_colors=len(order)), strict=True))
        for label, point in auto.groupby("integrator"):
            ax.scatter(point["wall_clock_s"], point["error"], marker="X", s=70,
                       color=palette.get(label, "k"), edgecolors="k", lw=0.6, zorder=6)  # fmt: skip
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        if tol:
            ax.axhline(tol, color="k", ls="--", lw=0.8)
        spread = m["seed_spread"].dropna()
        if len(spread):
            ax.axhspan(ax.get_ylim()[0], float(spread.iloc[0]), color="0.85", zorder=0)
            ax.axhline(float(spread.iloc[0]), color="0.5", lw=0.8)
        floor = m["floor"].dropna()
        if len(floor) and float(floor.iloc[0]) > 0:
            ax.axhline(float(floor.iloc[0]), color="0.3", ls=":", lw=1.0)
        for point, marker, size in ((paper, "*", 160), (rec, "o", 110)):
            hit = m[
                (m["integrator"] == INTEGRATOR_LABELS.get(point.get("integrator"), ""))
                & np.isclose(m["time_step"], point.get("time_step", -1.0), rtol=1e-6)
            ]
            if len(hit):
                ax.scatter(
                    hit["wall_clock_s"],
                    hit["error"],
                    marker=marker,
                    s=size,
                    facecolors="none",
                    edgecolors="k",
                    lw=1.2,
                    zorder=5,
                )
        ax.set_title(METRIC_TITLES.get(metric, metric), fontsize=9)
        ax.set_xlabel("compaction run time (s)")
        ax.set_ylabel("relative error")
    for ax in axes[len(metrics) :]:
        ax.set_axis_off()
    if axes[0].get_legend() is not None:
        axes[0].legend(fontsize=7, title=None)
    title = (
        "Work-precision: error against run time (time steps dt_c/5 ... dt_c/500 and 1e-7 s; "
        "crosses: time_step: auto)"
    )
    if rec:
        title += (
            f"\nrecommended (ring): {INTEGRATOR_LABELS.get(rec['integrator'])} at "
            f"{rec['time_step']:.3g} s = {rec['dt_over_dtc']:.3g} dt_c, "
            f"{rec['speed_up_steps']:.0f}x fewer steps and {rec['speed_up_wall_clock']:.1f}x "
            f"less run time than the paper's Gear-5 at 1e-7 s (star)"
        )
    fig.suptitle(title, fontsize=10)
    return fig


def stability_map(cells: pd.DataFrame, limits: pd.DataFrame | None = None):
    """One panel per integrator: cases (rows) x dt/dt_c (columns), coloured by outcome
    (stable, stopped by a guard: O overlap, E energy, N non-finite; refused; blown up without
    a guard). Black bars: the single-contact theory limit (strict); grey: practical; blue: the
    loaded packing's limit (``packing_limit``, where the limits have it)."""
    integrators = list(dict.fromkeys(cells["integrator"]))
    cases = list(dict.fromkeys(cells["case"]))
    fractions = sorted(cells["dt_over_dtc"].unique())
    cats = list(CATEGORY_COLOURS)
    cmap = ListedColormap([CATEGORY_COLOURS[c] for c in cats])
    fig = new_figure(3.0 + 2.6 * len(integrators), 1.2 + 0.32 * len(cases))
    axes = fig.subplots(1, len(integrators), squeeze=False, sharey=True).ravel()
    logf = np.log(fractions)
    for ax, integ in zip(axes, integrators, strict=True):
        grid = np.full((len(cases), len(fractions)), np.nan)
        d = cells[cells["integrator"] == integ]
        for _, row in d.iterrows():
            i = cases.index(row["case"])
            j = fractions.index(row["dt_over_dtc"])
            grid[i, j] = cats.index(row["category"])
            if row["category"] in ("guard", "blown_up") and isinstance(row["guard"], str):
                ax.text(
                    j,
                    i,
                    GUARD_LETTERS.get(row["guard"], "?"),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="k",
                )
        ax.pcolormesh(
            np.arange(len(fractions) + 1) - 0.5,
            np.arange(len(cases) + 1) - 0.5,
            np.ma.masked_invalid(grid),
            cmap=cmap,
            vmin=-0.5,
            vmax=len(cats) - 0.5,
            edgecolors="white",
            linewidth=0.8,
        )
        ax.set_ylim(len(cases) - 0.5, -0.5)
        if limits is not None:
            lim = limits[limits["integrator"] == integ]
            for _, row in lim.iterrows():
                i = cases.index(row["case"])
                for col, colour in (
                    ("theory_limit", "k"),
                    ("theory_practical_limit", "0.45"),
                    ("packing_limit", "tab:blue"),
                ):
                    v = row.get(col, np.nan)
                    if np.isfinite(v) and v > 0:
                        x = float(
                            np.interp(
                                np.log(v),
                                logf,
                                np.arange(len(fractions)),
                                left=-0.5,
                                right=len(fractions) - 0.5,
                            )
                        )
                        ax.plot([x, x], [i - 0.45, i + 0.45], color=colour, lw=2)
        ax.set_xticks(range(len(fractions)), [f"{f:g}" for f in fractions], fontsize=7, rotation=90)
        ax.set_yticks(range(len(cases)), cases, fontsize=8)
        ax.set_xlabel("dt / dt_c")
        ax.set_title(INTEGRATOR_LABELS.get(integ, integ), fontsize=9)
    handles = [Patch(color=CATEGORY_COLOURS[c], label=c.replace("_", " ")) for c in cats]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(cats), fontsize=8)
    fig.suptitle(
        "Stability map (letters: guard that stopped the run; bars: single-contact "
        "theory, black strict, grey practical; blue: the packing's highest mode)",
        fontsize=9,
    )
    return fig
