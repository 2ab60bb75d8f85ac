"""``controller.kind: decentralized``: the decentralized adaptive baseline, one agent per arm
estimating the load's parameters (readable form :mod:`.controller`, compiled form
:mod:`.kernel`)."""

from .controller import DecentralizedAdaptiveController, DecentralizedConfig, DecentralizedGains

__all__ = ["DecentralizedAdaptiveController", "DecentralizedConfig", "DecentralizedGains"]
