"""Plant kinds: ``plant.kind`` -> its configuration model, whose ``build(team, q0,
requirements)`` is the factory (``requirements``: what the disturbances need of the plant's
construction, coopmanip.disturbances.plant_requirements). The configuration model is the one
definition of a kind's options; the scenario schema takes its union from here.

Adding a plant kind: its module (the plant and its config model with ``build``) and one line in
``PLANT_KINDS``.
"""

from __future__ import annotations

from typing import Annotated, Any, Union

from pydantic import Discriminator, Tag

from ..errors import ConfigError
from .ideal import IdealConfig
from .mujoco_plant import MujocoSettings

PLANT_KINDS: dict[str, Any] = {"mujoco": MujocoSettings, "ideal": IdealConfig}
DEFAULT_KIND = "mujoco"


def _kind_of(value: Any) -> str:
    kind = value.get("kind", DEFAULT_KIND) if isinstance(value, dict) else value.kind
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant.kind: {kind!r} is not one of {sorted(PLANT_KINDS)}")
    return str(kind)


PlantConfig = Annotated[
    Union[tuple(Annotated[c, Tag(k)] for k, c in PLANT_KINDS.items())],  # type: ignore  # noqa: UP007
    Discriminator(_kind_of),
]


def config_model(kind: str) -> Any:
    if kind not in PLANT_KINDS:
        raise ConfigError("plant.kind", kind, f"one of {sorted(PLANT_KINDS)}")
    return PLANT_KINDS[kind]
