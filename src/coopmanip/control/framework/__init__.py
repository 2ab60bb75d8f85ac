"""``controller.kind: framework``: the paper's control framework (theory §3-§4): law (5) with
update law (6) in case A (:mod:`.case_a`: the load pose and the grasp points) or case B
(:mod:`.case_b`: the load pose and the joints), Table I's gains, the readable form
(:mod:`.controller`, dense matrices), the compiled form (:mod:`.kernels`, block by block per
arm) and case A's rigid-chain update map (:mod:`.update_map`)."""

from .controller import AdaptiveController, FrameworkConfig

__all__ = ["AdaptiveController", "FrameworkConfig"]
