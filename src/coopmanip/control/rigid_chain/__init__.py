"""``controller.kind: rigid_chain``: the rigid-chain adaptive law (theory §11), the load's
dynamics with the arms' reflected inertia, its composite update and joint-bias estimate, in
its readable and compiled forms (:mod:`.controller`)."""

from .controller import RigidChainController, RigidChainControllerConfig

__all__ = ["RigidChainController", "RigidChainControllerConfig"]
