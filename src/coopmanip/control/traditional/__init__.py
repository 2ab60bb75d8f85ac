"""``controller.kind: traditional``: the computed-torque load-pose PID with open-loop torque
allocation the paper contrasts case B against (readable form :mod:`.controller`, compiled form
:mod:`.kernel`)."""

from .controller import TraditionalConfig, TraditionalController

__all__ = ["TraditionalConfig", "TraditionalController"]
