"""``controller.kind: pd``: a joint-space PD with gravity compensation, the baseline most users
know, for a team that holds one load (the law in :mod:`.law`, readable, and :mod:`.kernel`,
compiled; its configuration in :mod:`.config`).

The package is the whole controller kind: adding it to coopmanip took this package and its
entry in :mod:`coopmanip.control.registry`; the loops, compare, campaign, the schema and the
tests pick it up from there.
"""

from .config import PDConfig
from .law import PDController

__all__ = ["PDConfig", "PDController"]
