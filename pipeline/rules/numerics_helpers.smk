# Numerics of the integrators (docs/numerics.md; library pipeline/numerics.py; config block
# numerics_study): rule `accuracy` (work-precision of Verlet and Gear-5 against closed forms
# and a reference compaction; the recommended time step) and rule `stability` (the stability
# map; fails if any cell blew up without a guard stop).
# Runs: {R}/numerics/...; tables: {R}/tables/accuracy_* and stability_*; figures in the report.
from pipeline import numerics

NUM = f"{R}/numerics"
NUMERICS_INTEGRATORS = "|".join(numerics.INTEGRATORS)


def _numerics_study():
    if "numerics_study" not in config:
        raise ValueError("config has no numerics_study block (see config/config.yaml)")
    return config["numerics_study"]


def _numerics_resource(rule_name, key, default):
    block = config.get("numerics_study", {}).get("resources", {})
    return int(block.get(rule_name, {}).get(key, default))


def _accuracy_seeds():
    return [int(s) for s in _numerics_study()["accuracy"]["macro"]["seeds"]]


def _accuracy_specimen(seed):
    return f"{NUM}/accuracy/specimens/seed{int(seed)}.zarr"


def accuracy_study_config(wildcards=None):
    return numerics.study_config(config, "accuracy")


def stability_study_config(wildcards=None):
    return numerics.study_config(config, "stability")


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
    cases = numerics.stability_cases(config)
    return [f"{NUM}/stability/{name}.csv" for name in cases]


wildcard_constraints:
    integrator=NUMERICS_INTEGRATORS,
    stability_case=r"[a-z][a-z0-9_]*",


def first_accuracy_specimen(wildcards):
    """The specimen the time-step sweep and the reference run use (the first seed)."""
    return _accuracy_specimen(_accuracy_seeds()[0])


def accuracy_specimen_of_seed(wildcards):
    """The specimen of one seed of the seed-spread runs."""
    return _accuracy_specimen(wildcards.seed)
