"""Plant kinds: ``plant.kind`` -> its configuration model, whose ``build(team, q0,
requirements)`` is the factory (``requirements``: what the disturbances need of the plant's
construction, coopmanip.disturbances.plant_requirements). The configuration model is the one
definition of a kind's options; the scenario schema takes its union from here.

Adding a plant kind: its module (the plant and its config model with ``build``) and one line in
``PlantConfig``.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Discriminator, Tag

from ..config import kind_of, lookup_kind, registered
from .ideal import IdealConfig
from .mujoco_plant import MujocoSettings
from .rigid_chain_plant import RigidChainConfig

# the registry: one line per kind (its config model, tagged with its kind)
PlantConfig = Annotated[
    Annotated[MujocoSettings, Tag("mujoco")]
    | Annotated[IdealConfig, Tag("ideal")]
    | Annotated[RigidChainConfig, Tag("rigid_chain")],
    Discriminator(lambda v: kind_of(v, DEFAULT_KIND)),
]
PLANT_KINDS: dict[str, Any] = registered(PlantConfig)
DEFAULT_KIND = "mujoco"


def config_model(kind: str) -> Any:
    """The configuration model of a kind; ConfigError listing the kinds that exist."""
    return lookup_kind(PLANT_KINDS, kind, "plant.kind")
