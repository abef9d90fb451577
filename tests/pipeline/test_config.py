"""The config schema: the shipped configs pass, bad values stop the workflow naming the field."""

from __future__ import annotations

import copy

import pytest
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate
from workflow_helpers import ROOT, load_config, snakemake

SCHEMA = str(ROOT / "config" / "config.schema.yaml")


@pytest.mark.parametrize("name", ["config.yaml", "quick.yaml"])
def test_shipped_configs_are_valid(name):
    validate(load_config(name), SCHEMA)


def _error(config: dict) -> str:
    with pytest.raises(WorkflowError) as info:
        validate(config, SCHEMA)
    return str(info.value)


def test_negative_speed_names_the_field(study_config):
    bad = copy.deepcopy(study_config)
    bad["scenarios"]["walls"]["speeds"] = [-1]
    msg = _error(bad)
    assert "['scenarios']['walls']['speeds']" in msg
    assert "-1 is less than or equal to the minimum of 0" in msg


def test_missing_seeds_names_the_field(study_config):
    bad = copy.deepcopy(study_config)
    del bad["seeds"]
    assert "'seeds' is a required property" in _error(bad)


def test_misspelt_key_is_rejected(study_config):
    bad = copy.deepcopy(study_config)
    bad["material"]["densty"] = 2600.0
    assert "'densty' was unexpected" in _error(bad)


@pytest.mark.parametrize(
    "path, value, fragment",
    [
        (("numerics", "integrator", "name"), "euler", "'euler' is not one of"),
        (("numerics", "time_step"), 0.0, "less than or equal to the minimum of 0"),
        (("material", "friction", "particle_particle"), -0.1, "less than the minimum of 0"),
        (("biaxial", "max_axial_strain"), 0.9, "greater than the maximum of 0.5"),
        (("seeds",), [], "should be non-empty"),
        (("specimen", "n"), 2.5, "is not of type 'integer'"),
    ],
)
def test_bad_values_are_rejected(study_config, path, value, fragment):
    bad = copy.deepcopy(study_config)
    node = bad
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    msg = _error(bad)
    assert fragment in msg
    assert "".join(f"['{k}']" for k in path) in msg or path[-1] in msg


def test_bad_value_stops_the_dry_run_before_any_job(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenarios:\n  walls:\n    speeds: [-1]\n")
    res = snakemake("-n", "--nolock", "--configfile", str(bad))
    assert res.returncode != 0
    out = res.stdout + res.stderr
    assert "Error validating config file" in out
    assert "['scenarios']['walls']['speeds']" in out
    assert "rule compact" not in out


def test_cross_field_check_names_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("figures:\n  reference_speed: 0.3\n")
    res = snakemake("-n", "--nolock", "--configfile", str(bad))
    assert res.returncode != 0
    assert "figures.reference_speed" in res.stdout + res.stderr
