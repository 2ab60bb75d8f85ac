"""The joint-space PD's options (``controller.kind: pd``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ...model.team import TeamModel
from ..allocation import WithAllocation
from ..reference import Reference
from .law import PDController


class PDConfig(WithAllocation):
    """``controller.kind: pd``: joint-space PD with gravity compensation (coopmanip.control.pd).
    Each joint's gains are fixed when the run starts from its own inertia there (B_jj at the
    start): K_p = B_jj omega^2, K_d = 2 zeta omega B_jj, so that every joint, wrist or shoulder,
    alone would respond with the same natural frequency and damping ratio (a constant gain
    for all joints either under-damps the shoulders or, at a 1 kHz loop, makes the light wrists
    unstable: K_d T_c / B_jj > 2)."""

    kind: Literal["pd"] = "pd"
    natural_frequency_rad_s: float = Field(
        50.0, gt=0, allow_inf_nan=False, description="each joint's natural frequency [rad/s]"
    )
    damping_ratio: float = Field(
        1.0, gt=0, allow_inf_nan=False, description="each joint's damping ratio"
    )
    gravity_compensation: bool = Field(
        True,
        description="add the arms' nonlinear effects b_R (gravity, Coriolis) and each arm's "
        "share J^T G^+ b_L of the load's weight to the PD torques (false: the PD alone)",
    )

    def build(self, team: TeamModel, reference: Reference) -> PDController:
        return PDController(
            team,
            reference,
            self.natural_frequency_rad_s,
            self.damping_ratio,
            self.gravity_compensation,
        )
