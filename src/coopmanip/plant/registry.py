"""Plant kinds: ``plant.kind`` -> its configuration model, whose ``build(team, q0,
requirements)`` is the factory (``requirements``: what the disturbances need of the plant's
construction, coopmanip.disturbances.plant_requirements). The configuration model is the one
definition of a kind's options; the scenario schema takes its union from here.

Adding a plant kind: its module (the plant and its config model with ``build``) and one line in
``PlantConfig``.
"""

from __future__ import annotations

from typing import Annotated, Any, get_args

from pydantic import Discriminator, Tag

from ..errors import ConfigError
from .ideal import IdealConfig
from .mujoco_plant import MujocoSettings
from .rigid_chain_plant import RigidChainConfig

# the registry: one line per kind (its config model, tagged with its kind)
PlantConfig = Annotated[
    Annotated[MujocoSettings, Tag("mujoco")]
    | Annotated[IdealConfig, Tag("ideal")]
    | Annotated[RigidChainConfig, Tag("rigid_chain")],
    Discriminator(lambda v: _kind_of(v)),
]
PLANT_KINDS: dict[str, Any] = {
    get_args(a)[1].tag: get_args(a)[0] for a in get_args(get_args(PlantConfig)[0])
}
DEFAULT_KIND = "mujoco"


def _kind_of(value: Any) -> str:
    """The tag of a block (its kind, the default kind when absent); pydantic refuses a tag
    that is not a registered kind, listing those that are."""
    kind = value.get("kind", DEFAULT_KIND) if isinstance(value, dict) else value.kind
    return str(kind)


def config_model(kind: str) -> Any:
    if kind not in PLANT_KINDS:
        raise ConfigError("plant.kind", kind, f"one of {sorted(PLANT_KINDS)}")
    return PLANT_KINDS[kind]
