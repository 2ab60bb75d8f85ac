"""Controller kinds: ``controller.kind`` -> its configuration model, whose ``build(team,
reference)`` is the factory. The configuration model is the one definition of a kind's options
(the scenario schema takes its union from here), and the allocation layer wraps whatever a
factory builds when ``controller.allocation`` asks for it.

Adding a controller kind: its module (the controller, its config model with ``build``) and one
line in ``ControllerConfig``.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Discriminator, Tag

from ..config import kind_of, lookup_kind, registered
from ..model.team import TeamModel
from .allocation import AllocatedController
from .base import Controller
from .baselines import TraditionalConfig
from .controller import FrameworkConfig
from .decentralized import DecentralizedConfig
from .rigid_chain import RigidChainControllerConfig

# the registry: one line per kind (its config model, tagged with its kind)
ControllerConfig = Annotated[
    Annotated[FrameworkConfig, Tag("framework")]
    | Annotated[TraditionalConfig, Tag("traditional")]
    | Annotated[DecentralizedConfig, Tag("decentralized")]
    | Annotated[RigidChainControllerConfig, Tag("rigid_chain")],
    Discriminator(lambda v: kind_of(v, DEFAULT_KIND)),
]
CONTROLLER_KINDS: dict[str, Any] = registered(ControllerConfig)
DEFAULT_KIND = "framework"


def config_model(kind: str) -> Any:
    """The configuration model of a kind; ConfigError listing the kinds that exist."""
    return lookup_kind(CONTROLLER_KINDS, kind, "controller.kind")


def build_controller(
    cfg: Any, team: TeamModel, reference: Any, control_period_s: float
) -> Controller:
    """The controller of a configuration, followed by the allocation layer when it asks."""
    ctrl: Controller = config_model(cfg.kind).build(cfg, team, reference)
    if cfg.allocation != "none" or cfg.compensates_friction:
        ctrl = AllocatedController(ctrl, cfg.allocation_settings(), control_period_s)
    return ctrl
