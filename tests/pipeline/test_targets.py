"""pipeline/targets.py: the resources of every rule come from the config, with no defaults."""

from __future__ import annotations

import pytest
from workflow_helpers import load_config

from pipeline import targets

STUDY_RULES = ("specimen", "compact", "biaxial", "aggregate", "figures")
NUMERICS_RULES = ("accuracy_runs", "accuracy_micro", "accuracy", "stability_case", "stability")


def test_every_rule_finds_its_resources_in_its_block():
    config = load_config("config.yaml")
    for name in STUDY_RULES:
        assert targets.rule_resources(config, name) == config["resources"][name]
    for name in NUMERICS_RULES:
        block = config["numerics_study"]["resources"][name]
        assert targets.rule_resources(config, name) == block


def test_missing_resources_name_the_field():
    config = load_config("config.yaml")
    del config["numerics_study"]["resources"]["stability"]
    with pytest.raises(ValueError, match=r"numerics_study\.resources\.stability"):
        targets.rule_resources(config, "stability")
    del config["numerics_study"]
    with pytest.raises(ValueError, match=r"resources\.accuracy"):
        targets.rule_resources(config, "accuracy")
