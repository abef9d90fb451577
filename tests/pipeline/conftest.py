"""Shared fixtures of the workflow tests (helpers live in workflow_helpers.py)."""

from __future__ import annotations

import pytest
from workflow_helpers import load_config


@pytest.fixture
def study_config() -> dict:
    return load_config("config.yaml")


@pytest.fixture
def quick_config() -> dict:
    return load_config("quick.yaml")
