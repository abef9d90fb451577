"""Which runs the study holds, and where their files live.

A compaction run is named by ``(scenario, case, seed)``. The *case* labels the variant of a
scenario: ``v<speed>`` for the scenarios that move walls at a speed (``walls``: one case per
speed, ``combined``: its single speed), ``p<pressure>`` for ``membrane`` (pressure only).
Speeds are formatted with ``%g`` (``0.50 -> v0.5``, ``0.01 -> v0.01``). The scenarios with
membranes have a wall model for their top and bottom walls (``scenarios.wall_model``: the
servo or the rigid wall under pressure, docs/solver.md): the default model's case has the plain
label, each compared model's case the suffix ``_<model>`` (``p5000_servo``) and runs on
``scenarios.wall_model.compare_seeds`` only.

Paths are relative to ``config["results_dir"]``::

    specimens/seed{seed}.zarr
    compaction/{scenario}/{case}/seed{seed}.zarr
    biaxial/{scenario}/{case}/seed{seed}.zarr
    tables/*.csv, tables/*.parquet
    figures/*.png
"""

from __future__ import annotations

from dataclasses import dataclass

SCENARIOS = ("walls", "membrane", "combined")
WALL_MODELS = ("servo", "pressure")

COMPACTION_TABLES = (
    "compaction_runs.csv",
    "compaction_summary.csv",
    "compaction_series.parquet",
    "density_profiles.csv",
)
BIAXIAL_TABLES = ("biaxial_runs.csv", "biaxial_summary.csv", "biaxial_series.parquet")
CHECK_TABLES = ("physical_checks.csv",)


@dataclass(frozen=True)
class Case:
    """One compaction variant: scenario, case label, wall speed (m/s; None for membrane) and
    the top and bottom walls' model while the membranes are on (None for ``walls``)."""

    scenario: str
    case: str
    speed: float | None
    wall_model: str | None = None
    compared: bool = False  # a model other than the default: runs on the compare seeds only


def wall_models(config: dict) -> tuple[str, list[str]]:
    """(default wall model, the models compared with it) of ``scenarios.wall_model``; without
    the block: the servo alone."""
    block = config["scenarios"].get("wall_model", {})
    default = block.get("default", "servo")
    return default, [m for m in block.get("compare", []) if m != default]


def case_seeds(config: dict, case: Case) -> list[int]:
    """The seeds a case runs on: every seed, or for a compared wall model the
    ``compare_seeds`` (default: the first seed) that are among them."""
    seeds = [int(s) for s in config["seeds"]]
    if not case.compared:
        return seeds
    want = config["scenarios"].get("wall_model", {}).get("compare_seeds", seeds[:1])
    return [s for s in seeds if s in [int(w) for w in want]]


def _membrane_cases(config: dict, scenario: str, label: str, speed: float | None) -> list[Case]:
    default, compare = wall_models(config)
    cases = [Case(scenario, label, speed, default)]
    return cases + [Case(scenario, f"{label}_{m}", speed, m, True) for m in compare]


def speed_label(speed: float) -> str:
    """Case label of a wall speed in m/s: ``0.01 -> 'v0.01'``."""
    return f"v{float(speed):g}"


def pressure_label(pressure: float) -> str:
    """Case label of a pressure in N/m: ``5000 -> 'p5000'``."""
    return f"p{float(pressure):g}"


def compaction_cases(config: dict, scenario: str | None = None) -> list[Case]:
    """All compaction cases of the config (of one scenario if given), in config order."""
    sc = config["scenarios"]
    cases: list[Case] = []
    if "walls" in sc:
        cases += [Case("walls", speed_label(v), float(v)) for v in sc["walls"]["speeds"]]
    if "membrane" in sc:
        label = pressure_label(sc["membrane"]["pressure"])
        cases += _membrane_cases(config, "membrane", label, None)
    if "combined" in sc:
        v = float(sc["combined"]["speed"])
        cases += _membrane_cases(config, "combined", speed_label(v), v)
    if scenario is not None:
        cases = [c for c in cases if c.scenario == scenario]
    return cases


def find_case(config: dict, scenario: str, case: str) -> Case:
    """The :class:`Case` of a scenario and case label; ValueError naming the valid ones."""
    for c in compaction_cases(config, scenario):
        if c.case == case:
            return c
    valid = [c.case for c in compaction_cases(config, scenario)]
    raise ValueError(f"no case {case!r} in scenario {scenario!r} of the config (have {valid})")


def biaxial_cases(config: dict) -> list[Case]:
    """The compaction cases that feed a biaxial test (``biaxial.walls_speeds`` filters walls)."""
    speeds = config.get("biaxial", {}).get("walls_speeds")
    out = []
    for c in compaction_cases(config):
        if c.scenario == "walls" and speeds is not None:
            if not any(abs(c.speed - float(v)) <= 1e-12 for v in speeds):
                continue
        out.append(c)
    return out


def results_dir(config: dict) -> str:
    """The output root (``results_dir``, default ``results``), without a trailing slash."""
    return str(config.get("results_dir", "results")).rstrip("/") or "."


def specimen_path(config: dict, seed: int) -> str:
    """Specimen store of one seed."""
    return f"{results_dir(config)}/specimens/seed{int(seed)}.zarr"


def compaction_path(config: dict, scenario: str, case: str, seed: int) -> str:
    """Run store of one compaction run."""
    return f"{results_dir(config)}/compaction/{scenario}/{case}/seed{int(seed)}.zarr"


def biaxial_path(config: dict, scenario: str, case: str, seed: int) -> str:
    """Run store of the biaxial test on one compacted specimen."""
    return f"{results_dir(config)}/biaxial/{scenario}/{case}/seed{int(seed)}.zarr"


def compaction_stores(config: dict, scenario: str | None = None) -> list[str]:
    """Every compaction run store (of one scenario if given) over all seeds."""
    return [
        compaction_path(config, c.scenario, c.case, s)
        for c in compaction_cases(config, scenario)
        for s in case_seeds(config, c)
    ]


def biaxial_stores(config: dict) -> list[str]:
    """Every biaxial run store over all seeds."""
    return [
        biaxial_path(config, c.scenario, c.case, s)
        for c in biaxial_cases(config)
        for s in case_seeds(config, c)
    ]


def table_paths(config: dict) -> dict[str, str]:
    """The aggregate tables, by file name."""
    root = results_dir(config)
    names = COMPACTION_TABLES + BIAXIAL_TABLES + CHECK_TABLES
    return {name: f"{root}/tables/{name}" for name in names}


def reference_case(config: dict) -> Case:
    """The walls case the paper compares against (``figures.reference_speed``, 0.01 m/s)."""
    want = float(config["figures"]["reference_speed"])
    for c in compaction_cases(config, "walls"):
        if abs(c.speed - want) <= 1e-12:
            return c
    raise ValueError(
        f"figures.reference_speed = {want} m/s is not one of scenarios.walls.speeds "
        f"{config['scenarios']['walls']['speeds']}"
    )


# Figures: file name -> (category, caption file stem). Order = report order.
FIGURES = {
    "fig03_size_distribution.png": ("Specimen", "fig03"),
    "fig04_initial_arrangement.png": ("Specimen", "fig04"),
    "fig05_reaction_force_walls.png": ("Compaction", "fig05"),
    "fig06_force_networks_walls.png": ("Compaction", "fig06"),
    "fig07_specimen_walls.png": ("Compaction", "fig07"),
    "fig08_kinetic_energy.png": ("Compaction", "fig08"),
    "fig09_reaction_force_membrane.png": ("Compaction", "fig09"),
    "fig10_force_network_membrane.png": ("Compaction", "fig10"),
    "fig11_specimen_membrane.png": ("Compaction", "fig11"),
    "fig12_reaction_force_combined.png": ("Compaction", "fig12"),
    "fig13_specimen_combined.png": ("Compaction", "fig13"),
    "biaxial_stress_ratio.png": ("Biaxial", "biaxial_stress_ratio"),
    "biaxial_volumetric_strain.png": ("Biaxial", "biaxial_volumetric_strain"),
    "biaxial_friction_angle.png": ("Biaxial", "biaxial_friction_angle"),
    "biaxial_results_table.html": ("Biaxial", "biaxial_results_table"),
    "compaction_results_table.html": ("Compaction", "compaction_results_table"),
    "compaction_density_profiles.png": ("Compaction", "compaction_density_profiles"),
}


def figure_path(config: dict, name: str) -> str:
    """Path of one figure file (a key of :data:`FIGURES`)."""
    return f"{results_dir(config)}/figures/{name}"


def table_paths_by_key(config: dict) -> dict[str, str]:
    """The aggregate tables keyed by an identifier (``compaction_runs`` ...), for rule outputs."""
    return {name.split(".")[0]: path for name, path in table_paths(config).items()}


def figure_key(name: str) -> str:
    """Identifier of a figure file name (``fig05_reaction_force_walls.png -> fig05``...)."""
    stem = name.rsplit(".", 1)[0]
    return stem.split("_")[0] if stem.startswith("fig") else stem
