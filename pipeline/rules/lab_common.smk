# Functions of the element-test rules (envelope.smk, size_effect.smk): the config blocks
# envelope and size_effect resolved to cases, paths and params. Library: pipeline/lab/.
from pipeline.lab import sweep as _sweep
from pipeline.lab import size as _size


def _check_envelope():
    """Cross-field checks of the envelope block; a clear error before any job."""
    env = config["envelope"]
    errors = []
    if not any(abs(float(env["map_pressure"]) - float(p)) <= 1e-9 for p in env["pressures"]):
        errors.append(
            f"envelope.map_pressure = {env['map_pressure']} N/m is not one of "
            f"envelope.pressures {env['pressures']}"
        )
    try:
        _sweep.snapshot_strains(
            float(env["snapshot_strain_step"]), float(config["biaxial"]["max_axial_strain"])
        )
        _sweep.sweep_cases(config)
    except ValueError as err:
        errors.append(str(err))
    if errors:
        raise ValueError("invalid config:\n  " + "\n  ".join(errors))


def envelope_figure_names():
    """Figure file name -> caption stem of rule envelope_figures."""
    names = {
        "biaxial_mohr_envelope.png": "biaxial_mohr_envelope",
        "biaxial_critical_state.png": "biaxial_critical_state",
        "biaxial_fabric_rose.png": "biaxial_fabric_rose",
        "biaxial_fabric_series.png": "biaxial_fabric_series",
    }
    for c in _sweep.sweep_cases(config):
        names[f"biaxial_strain_map_{c.scenario}_{c.case}.png"] = "biaxial_strain_map"
    return names


def envelope_figure_outputs():
    return {
        name.rsplit(".", 1)[0]: report(
            f"{R}/figures/{name}", caption=f"../report/{caption}.rst", category="Element tests"
        )
        for name, caption in envelope_figure_names().items()
    }


def envelope_table_outputs():
    return {name.split(".")[0]: f"{R}/tables/{name}" for name in _sweep.ENVELOPE_TABLES}


def envelope_scene_config(wildcards):
    keys = ("material", "membrane", "servo", "numerics", "record", "biaxial", "envelope")
    return {k: config[k] for k in keys}


def envelope_compacted(wildcards):
    targets.find_case(config, wildcards.scenario, wildcards.case)
    return targets.compaction_path(config, wildcards.scenario, wildcards.case, wildcards.seed)


def envelope_map_stores(wildcards):
    """The strain-map tests (figures.seed at envelope.map_pressure), keyed by preparation."""
    seed = int(config["figures"]["seed"])
    p = float(config["envelope"]["map_pressure"])
    return {
        f"biaxial_strain_map_{c.scenario}_{c.case}": _sweep.envelope_path(
            config, p, c.scenario, c.case, seed
        )
        for c in _sweep.sweep_cases(config)
    }


def envelope_settings(wildcards):
    return dict(config["envelope"])


def biaxial_analysis(wildcards):
    return dict(config["biaxial"]["analysis"])


def figures_seed(wildcards):
    return int(config["figures"]["seed"])


# ---- size effect ------------------------------------------------------------------------------
def size_config():
    return _size.scaled_config(config, float(config["size_effect"]["factor"]))


def size_case():
    """The compaction case of size_effect.specimen."""
    entry = config["size_effect"]["specimen"]
    cases = targets.compaction_cases(config, entry["scenario"])
    if "speed" in entry:
        want = float(entry["speed"])
        cases = [c for c in cases if c.speed is not None and abs(c.speed - want) <= 1e-12]
    if not cases:
        raise ValueError(f"invalid config:\n  size_effect.specimen = {entry}: no such compaction case")
    return cases[0]


def size_specimen_params(wildcards):
    cfg = size_config()
    spec = cfg["specimen"]
    return {
        "seed": int(wildcards.seed),
        "n": int(spec["n"]),
        "box": dict(spec["box"]),
        "grading": spec.get("grading"),
        "density": float(cfg["material"]["density"]),
        "thickness": float(cfg["material"]["thickness"]),
    }


def size_compaction_scene(wildcards, input):
    cfg = size_config()
    case = targets.find_case(cfg, wildcards.scenario, wildcards.case)
    return scenarios.compaction_scene(
        cfg, case.scenario, case.speed, int(wildcards.seed), str(input.specimen)
    )


def size_biaxial_params(wildcards):
    cfg = size_config()
    keys = ("material", "membrane", "servo", "numerics", "record", "biaxial")
    return {k: cfg[k] for k in keys}


def size_stores():
    """(base stores at N, stores at factor x N): the biaxial tests of size_effect.seeds."""
    case = size_case()
    seeds = [int(s) for s in config["size_effect"]["seeds"]]
    big = size_config()
    return (
        [targets.biaxial_path(config, case.scenario, case.case, s) for s in seeds],
        [targets.biaxial_path(big, case.scenario, case.case, s) for s in seeds],
    )


def size_numbers(wildcards):
    return [int(config["specimen"]["n"]), int(size_config()["specimen"]["n"])]


def size_precision(wildcards):
    return float(config["size_effect"]["precision_deg"])


if "envelope" in config:
    _check_envelope()
if "size_effect" in config:
    size_case()
    SIZE_R = size_config()["results_dir"]
