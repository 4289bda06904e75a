"""Scenario layer: TOML files into typed, validated objects, and those into a model."""
from ..common.errors import ScenarioError
from .load import Scenario, load_scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario"]
