# Helpers shared by the rules: paths, target lists, params and resources from the config,
# then those of the numerics studies (last section). The logic lives in pipeline/targets.py,
# pipeline/scenarios.py and pipeline/numerics/; these are thin adapters.
from pipeline import scenarios, targets
from pipeline.numerics import study as numerics_study
from pipeline.numerics import theory as numerics_theory

R = targets.results_dir(config)
SEEDS = [int(s) for s in config["seeds"]]


wildcard_constraints:
    scenario="walls|membrane|combined",
    case=r"[vp][0-9.e+-]+",
    seed=r"\d+",


def _check_config():
    """Cross-field checks the schema cannot express; a clear error before any job."""
    errors = []
    box = config["specimen"]["box"]
    if not (box["right"] > box["left"] and box["top"] > box["bottom"]):
        errors.append("specimen.box: need right > left and top > bottom")
    if int(config["figures"]["seed"]) not in SEEDS:
        errors.append(f"figures.seed = {config['figures']['seed']} is not one of seeds {SEEDS}")
    try:
        targets.reference_case(config)
    except ValueError as err:
        errors.append(str(err))
    want = float(config["figures"]["network_displacement"])
    if not any(abs(want - float(u)) <= 1e-12 for u in config["record"]["snapshot_displacements"]):
        errors.append(
            f"figures.network_displacement = {want} m is not one of "
            f"record.snapshot_displacements {config['record']['snapshot_displacements']}"
        )
    for name in ("membrane", "combined"):
        hold = config["scenarios"][name]["hold"]
        if hold["max_time"] < hold["min_time"]:
            errors.append(f"scenarios.{name}.hold: max_time < min_time")
    hold = config["biaxial"]["isotropic_hold"]
    if hold["max_time"] < hold["min_time"]:
        errors.append("biaxial.isotropic_hold: max_time < min_time")
    for v in config["biaxial"].get("walls_speeds") or []:
        if not any(abs(float(v) - float(s)) <= 1e-12 for s in config["scenarios"]["walls"]["speeds"]):
            errors.append(f"biaxial.walls_speeds: {v} m/s is not one of scenarios.walls.speeds")
    if errors:
        raise ValueError("invalid config:\n  " + "\n  ".join(errors))


_check_config()


# ---- target lists ---------------------------------------------------------------------------
def specimen_stores():
    return [targets.specimen_path(config, s) for s in SEEDS]


def compaction_stores(scenario=None):
    return targets.compaction_stores(config, scenario)


def biaxial_stores():
    return targets.biaxial_stores(config)


def table_files():
    return list(targets.table_paths(config).values())


def figure_files():
    return [targets.figure_path(config, name) for name in targets.FIGURES]


def all_targets():
    return table_files() + figure_files()


# ---- params and resources -------------------------------------------------------------------
def resource(rule_name, key):
    """``threads``, ``mem_mb`` (MB) or ``runtime`` (minutes) of a rule, from the config."""
    return int(targets.rule_resources(config, rule_name)[key])


def specimen_params(wildcards):
    """Arguments of solver.specimen.generate_specimen for one seed."""
    spec = config["specimen"]
    return {
        "seed": int(wildcards.seed),
        "n": int(spec["n"]),
        "box": dict(spec["box"]),
        "grading": spec.get("grading"),
        "density": float(config["material"]["density"]),
        "thickness": float(config["material"]["thickness"]),
    }


def compaction_input(wildcards):
    return targets.specimen_path(config, wildcards.seed)


def compaction_scene_params(wildcards, input):
    """The full scene dict of one compaction run (a params change reruns the job)."""
    case = targets.find_case(config, wildcards.scenario, wildcards.case)
    return scenarios.compaction_scene(
        config, case.scenario, case.speed, int(wildcards.seed), str(input.specimen)
    )


def biaxial_input(wildcards):
    targets.find_case(config, wildcards.scenario, wildcards.case)
    return targets.compaction_path(config, wildcards.scenario, wildcards.case, wildcards.seed)


def biaxial_config_params(wildcards):
    """The config blocks a biaxial scene is built from (the box comes from the store)."""
    keys = ("material", "membrane", "servo", "numerics", "record", "biaxial")
    return {k: config[k] for k in keys}


def aggregate_params(wildcards):
    return {
        "snapshot_displacement": float(config["figures"]["network_displacement"]),
        "analysis": dict(config["biaxial"]["analysis"]),
        "thickness": float(config["material"]["thickness"]),
        "runs": targets.run_table(config),
    }


def figure_params(wildcards):
    ref = targets.reference_case(config)
    membrane = targets.compaction_cases(config, "membrane")[0]
    combined = targets.compaction_cases(config, "combined")[0]
    seed = int(config["figures"]["seed"])
    return {
        "seed": seed,
        "dpi": int(config["figures"]["dpi"]),
        "network_displacement": float(config["figures"]["network_displacement"]),
        "reference": {"scenario": "walls", "case": ref.case, "speed": ref.speed},
        "walls_cases": [
            {"case": c.case, "speed": c.speed} for c in targets.compaction_cases(config, "walls")
        ],
        "membrane_case": membrane.case,
        "combined_case": combined.case,
    }


def figure_stores(wildcards):
    """The run stores the single-specimen figures draw (figures.seed)."""
    seed = int(config["figures"]["seed"])
    stores = {
        f"walls_{c.case}": targets.compaction_path(config, "walls", c.case, seed)
        for c in targets.compaction_cases(config, "walls")
    }
    for name in ("membrane", "combined"):
        c = targets.compaction_cases(config, name)[0]
        stores[name] = targets.compaction_path(config, name, c.case, seed)
    stores["specimen"] = targets.specimen_path(config, seed)
    return stores


def figure_dpi(wildcards):
    return int(config["figures"]["dpi"])


def figure_inputs(wildcards):
    """Tables and the run stores the figures draw, by name."""
    files = dict(targets.table_paths_by_key(config))
    files.update(figure_stores(wildcards))
    # Figs 3-4 come from rule specimen_figures; listed so that `figures` builds every figure.
    for name in ("fig03_size_distribution.png", "fig04_initial_arrangement.png"):
        files[targets.figure_key(name)] = targets.figure_path(config, name)
    return files


def figure_outputs():
    """The figures of the `figures` rule (all but Figs 3-4), wrapped for the report."""
    out = {}
    for name, (category, caption) in targets.FIGURES.items():
        if name.startswith(("fig03", "fig04")):
            continue
        out[targets.figure_key(name)] = report(
            targets.figure_path(config, name),
            caption=f"../report/{caption}.rst",
            category=category,
        )
    return out


# ---- the numerics studies (rules in numerics.smk) ------------------------------------------
NUM = f"{R}/numerics"
NUMERICS_INTEGRATORS = "|".join(numerics_theory.INTEGRATORS)


def _numerics_study():
    if "numerics_study" not in config:
        raise ValueError("config has no numerics_study block (see config/config.yaml)")
    return config["numerics_study"]


def _accuracy_seeds():
    return [int(s) for s in _numerics_study()["accuracy"]["macro"]["seeds"]]


def _accuracy_specimen(seed):
    return f"{NUM}/accuracy/specimens/seed{int(seed)}.zarr"


def accuracy_study_config(wildcards=None):
    return numerics_study.study_config(config, "accuracy")


def stability_study_config(wildcards=None):
    return numerics_study.study_config(config, "stability")


def accuracy_inputs(wildcards):
    ns = _numerics_study()
    return {
        "micro": f"{NUM}/accuracy/micro.csv",
        "reference": f"{NUM}/accuracy/reference.csv",
        "sweeps": [f"{NUM}/accuracy/sweep/{i}.csv" for i in ns["integrators"]],
        "spread": [f"{NUM}/accuracy/spread/seed{s}.csv" for s in _accuracy_seeds()],
    }


def accuracy_servo_times(wildcards):
    """Servo relaxation times of the config's force-controlled walls (s), for the notes."""
    out = {"servo.time": float(config["servo"]["time"])}
    biaxial = config.get("biaxial", {}).get("servo")
    if biaxial:
        out["biaxial.servo.time"] = float(biaxial["time"])
    return out


def stability_inputs(wildcards):
    cases = numerics_study.stability_cases(config)
    return [f"{NUM}/stability/{name}.csv" for name in cases]


wildcard_constraints:
    integrator=NUMERICS_INTEGRATORS,
    stability_case=r"[a-z][a-z0-9_]*",


def first_accuracy_specimen(wildcards):
    """The specimen the time-step sweep and the reference run use (the first seed)."""
    return _accuracy_specimen(_accuracy_seeds()[0])


def accuracy_specimen_params(wildcards):
    """Arguments of pipeline.runs.make_specimen for one accuracy specimen."""
    return numerics_study.accuracy_specimen_params(config, int(wildcards.seed))


def accuracy_specimen_of_seed(wildcards):
    """The specimen of one seed of the seed-spread runs."""
    return _accuracy_specimen(wildcards.seed)
