"""Controller kinds: ``controller.kind`` -> its configuration model, whose ``build(team,
reference)`` is the factory. The configuration model is the one definition of a kind's options
(the scenario schema takes its union from here), and the allocation layer wraps whatever a
factory builds when ``controller.allocation`` asks for it.

Adding a controller kind: its package (the controller, its config model with ``build``, its
compiled law; coopmanip.control.pd is the smallest) and its entry here (the import and one
line in ``ControllerConfig``). The schema, the loops, compare (``--controllers KIND``), the
public API (the package's ``__all__``) and the registry's tests take it from here.
"""

from __future__ import annotations

import sys
from typing import Annotated, Any

from pydantic import Discriminator, Tag

from ..config import kind_of, lookup_kind, registered
from ..model.team import TeamModel
from .allocation import AllocatedController
from .base import Controller
from .decentralized import DecentralizedConfig
from .framework import FrameworkConfig
from .pd import PDConfig
from .rigid_chain import RigidChainControllerConfig
from .traditional import TraditionalConfig

# the registry: one line per kind (its config model, tagged with its kind)
ControllerConfig = Annotated[
    Annotated[FrameworkConfig, Tag("framework")]
    | Annotated[TraditionalConfig, Tag("traditional")]
    | Annotated[DecentralizedConfig, Tag("decentralized")]
    | Annotated[RigidChainControllerConfig, Tag("rigid_chain")]
    | Annotated[PDConfig, Tag("pd")],
    Discriminator(lambda v: kind_of(v, DEFAULT_KIND)),
]
CONTROLLER_KINDS: dict[str, Any] = registered(ControllerConfig)
DEFAULT_KIND = "framework"


def kind_exports() -> dict[str, Any]:
    """What each kind's package exports (its ``__all__``), by name: the public API's share of
    the controller kinds (``from coopmanip import PDController``), from the registry alone."""
    out: dict[str, Any] = {}
    for model in CONTROLLER_KINDS.values():
        package = sys.modules[model.__module__.rsplit(".", 1)[0]]
        for name in getattr(package, "__all__", ()):
            out[name] = getattr(package, name)
    return out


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
