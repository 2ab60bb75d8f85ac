"""Controller kinds: ``controller.kind`` -> its configuration model, whose ``build(team,
reference)`` is the factory. The configuration model is the one definition of a kind's options
(the scenario schema takes its union from here), and the allocation layer wraps whatever a
factory builds when ``controller.allocation`` asks for it.

Adding a controller kind: its module (the controller, its config model with ``build``) and one
line in ``ControllerConfig``.
"""

from __future__ import annotations

from typing import Annotated, Any, get_args

from pydantic import Discriminator, Tag

from ..errors import ConfigError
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
    Discriminator(lambda v: _kind_of(v)),
]
CONTROLLER_KINDS: dict[str, Any] = {
    get_args(a)[1].tag: get_args(a)[0] for a in get_args(get_args(ControllerConfig)[0])
}
DEFAULT_KIND = "framework"


def _kind_of(value: Any) -> str:
    """The tag of a block (its kind, the default kind when absent); pydantic refuses a tag
    that is not a registered kind, listing those that are."""
    kind = value.get("kind", DEFAULT_KIND) if isinstance(value, dict) else value.kind
    return str(kind)


def config_model(kind: str) -> Any:
    """The configuration model of a kind; ConfigError listing the kinds that exist."""
    if kind not in CONTROLLER_KINDS:
        raise ConfigError("controller.kind", kind, f"one of {sorted(CONTROLLER_KINDS)}")
    return CONTROLLER_KINDS[kind]


def build_controller(
    cfg: Any, team: TeamModel, reference: Any, control_period_s: float
) -> Controller:
    """The controller of a configuration, followed by the allocation layer when it asks."""
    ctrl: Controller = config_model(cfg.kind).build(cfg, team, reference)
    if cfg.allocation != "none":
        ctrl = AllocatedController(ctrl, cfg.allocation_settings(), control_period_s)
    return ctrl
