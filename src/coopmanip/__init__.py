"""coopmanip: adaptive cooperative manipulation of one rigid load by n >= 2 arms.

The public API, flat (imported on first use, so that ``import coopmanip`` stays light)::

    from coopmanip import TeamModel, paper_team, solve_initial_configuration
    from coopmanip import AdaptiveController, RigidChainController, Sinusoid, MujocoPlant
    from coopmanip import load_scenario, build, run_closed_loop, run_scenario

The docstrings cite the mathematics they implement as "theory §N" and by equation label
("(5)", "(11a)"): the sections and labels of docs/theory.md.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import ConfigError, CoopmanipError, DivergenceError, IKError, ModelError
from .kernelcache import configure as _configure_kernel_cache

_configure_kernel_cache()  # (numba's cache keyed per module: coopmanip.kernelcache)

_LAZY = {
    # model
    "TeamModel": "coopmanip.model.team",
    "TeamSpec": "coopmanip.model.team",
    "TeamState": "coopmanip.model.team",
    "TeamQuantities": "coopmanip.model.team",
    "ArmMount": "coopmanip.model.team",
    "LoadSpec": "coopmanip.model.load",
    "Grasp": "coopmanip.model.load",
    "builtin_arm": "coopmanip.model.arms",
    "custom_arm": "coopmanip.model.arms",
    "paper_team": "coopmanip.model.scenes",
    "paper_load": "coopmanip.model.scenes",
    "ring_team": "coopmanip.model.scenes",
    "solve_initial_configuration": "coopmanip.model.ik",
    # control (and every controller kind's package exports: control.registry.kind_exports)
    "Command": "coopmanip.control.command",
    "GainsA": "coopmanip.control.gains",
    "GainsB": "coopmanip.control.gains",
    "Sinusoid": "coopmanip.control.reference",
    "MinimumJerk": "coopmanip.control.reference",
    "AllocatedController": "coopmanip.control.allocation",
    "AllocationSettings": "coopmanip.control.allocation",
    # plants and disturbances
    "MujocoPlant": "coopmanip.plant.mujoco_plant",
    "MujocoSettings": "coopmanip.plant.mujoco_plant",
    "IdealPlant": "coopmanip.plant.ideal",
    "PlantInput": "coopmanip.plant.base",
    "TorqueSaturation": "coopmanip.disturbances",
    "TorqueBias": "coopmanip.disturbances",
    "JointFailure": "coopmanip.disturbances",
    "LoadWrench": "coopmanip.disturbances",
    "PayloadMismatch": "coopmanip.disturbances",
    "Collision": "coopmanip.disturbances",
    # scenarios and runs
    "load_scenario": "coopmanip.scenario.schema",
    "Scenario": "coopmanip.scenario.schema",
    "build": "coopmanip.sim.build",
    "run_closed_loop": "coopmanip.sim.runner",
    "RunLog": "coopmanip.runlog",
    "run_scenario": "coopmanip.experiments.job",
}

__all__ = ["CoopmanipError", "ConfigError", "DivergenceError", "IKError", "ModelError", *_LAZY]


def _installed_version() -> str:
    """The version of the installed distribution (pyproject.toml's, the one definition)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("coopmanip")
    except PackageNotFoundError:  # (the sources on PYTHONPATH without an install)
        return "0+unknown"


__version__ = _installed_version()


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    else:  # what a controller kind's package exports (coopmanip.control.registry)
        from .control.registry import kind_exports

        if name not in kind_exports():
            raise AttributeError(f"module 'coopmanip' has no attribute {name!r}")
        value = kind_exports()[name]
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    from .control.registry import kind_exports

    return sorted({*__all__, *kind_exports()})
