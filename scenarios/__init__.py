"""Scenarios: declarative descriptions of what happens to the grasp over time.

Each module here defines one :class:`~scenarios.base.Scenario` as ``SCENARIO``; this registry
maps its command-line name (``paper-disturbances``) to it. Run one with ``talon run NAME`` or
``python scenarios/NAME.py`` (underscores in the file name).
"""

from __future__ import annotations

import importlib

from robustness.errors import did_you_mean

from .base import (
    Constant,
    Disturbance,
    Keyframes,
    Ramp,
    Scenario,
    ScenarioError,
    Sensing,
    SmoothPulse,
)

__all__ = [
    "Constant",
    "Disturbance",
    "Keyframes",
    "Ramp",
    "SCENARIO_MODULES",
    "Scenario",
    "ScenarioError",
    "Sensing",
    "SmoothPulse",
    "UnknownScenarioError",
    "all_scenarios",
    "get_scenario",
    "scenario_names",
]

SCENARIO_MODULES = {
    "hold": "scenarios.hold",
    "paper-disturbances": "scenarios.paper_disturbances",
    "paper-disturbances-sensed": "scenarios.paper_disturbances_sensed",
    "squeeze": "scenarios.squeeze",
    "pull-out": "scenarios.pull_out",
}
"""Scenario name -> module defining ``SCENARIO``, in the order ``talon run --list`` shows."""


class UnknownScenarioError(ScenarioError):
    """No scenario has this name; the message names the nearest one when the name is a near miss
    (``paper-disturbance``: ``did you mean 'paper-disturbances'?``) and lists the available ones."""

    def __init__(self, name: str) -> None:
        hint = did_you_mean(name, SCENARIO_MODULES)
        available = f"available: {', '.join(SCENARIO_MODULES)}"
        super().__init__(
            "scenario", name, f"no such scenario; {hint} ({available})" if hint else f"no such scenario; {available}"
        )
        self.name = name


def scenario_names() -> tuple[str, ...]:
    """The registered scenario names."""
    return tuple(SCENARIO_MODULES)


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``.

    Raises:
        UnknownScenarioError: no such scenario (the message lists the available ones).
    """
    module = SCENARIO_MODULES.get(name)
    if module is None:
        raise UnknownScenarioError(name)
    scenario = importlib.import_module(module).SCENARIO
    if scenario.name != name:  # a registry entry pointing at the wrong module
        raise ScenarioError(f"{module}.SCENARIO.name", scenario.name, f"must be {name!r}")
    return scenario


def all_scenarios() -> list[Scenario]:
    """Every registered scenario, in registry order."""
    return [get_scenario(name) for name in SCENARIO_MODULES]
