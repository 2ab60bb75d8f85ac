"""Each compiled law's code and the layout of its packed parameters (coopmanip.control.base.
PackedLayout): what a controller packs into its CompiledLaw and what coopmanip.control.laws
unpacks for its kernel, in one place below both."""

from __future__ import annotations

from .base import PackedLayout

# ruff: noqa: N802  (RIGID_CHAIN_LAYOUT_N: a layout)

LAW_CASE_A, LAW_CASE_B, LAW_TRADITIONAL, LAW_DECENTRALIZED, LAW_RIGID_CHAIN = 0, 1, 2, 3, 4
# the codes coopmanip.control.laws.law_step has a branch for (any other is refused by name)
LAW_CODES = {
    LAW_CASE_A: "case A",
    LAW_CASE_B: "case B",
    LAW_TRADITIONAL: "traditional",
    LAW_DECENTRALIZED: "decentralized",
    LAW_RIGID_CHAIN: "rigid-chain",
}


def case_a_layout(S: int, U: int) -> PackedLayout:
    return PackedLayout(
        [
            ("K_I", S),
            ("K_P", S),
            ("K_D", S),
            ("G1", S),
            ("G2", S),
            ("gamma", U),
            ("sigma", U),
            ("k_null", 1),
        ],  # fmt: skip
        ["adaptive", "paper_ff", "pd_identity"],
    )


def case_b_layout(N: int, U: int) -> PackedLayout:
    return PackedLayout(
        [
            ("K_I", 6),
            ("K_P", 6),
            ("K_D", 6),
            ("G4", 6),
            ("G5", 6),
            ("G7", N),
            ("gamma", U),
            ("sigma", U),
        ],  # fmt: skip
        ["adaptive", "pd_identity"],
    )


TRADITIONAL_LAYOUT = PackedLayout([("K_I", 6), ("K_P", 6), ("K_D", 6), ("G4", 6), ("G5", 6)])
DECENTRALIZED_LAYOUT = PackedLayout([("lam", 2), ("K_D", 6), ("Gamma", 7)])


def RIGID_CHAIN_LAYOUT_N(n: int, U: int, N: int) -> PackedLayout:  # noqa: N802  (a layout)
    return PackedLayout(
        [
            ("K_I", 6),
            ("K_P", 6),
            ("K_D", 6),
            ("G1", 6),
            ("G2", 6),
            ("gamma_w", U),
            ("sigma_w", U),
            ("gamma_tau", (U - 6) ** 2),
            ("squeeze", 6 * (n - 1)),
            ("bound", 1),
            ("dead_zone", 1),
            ("prediction", 2),
            ("q_lower", N),
            ("q_upper", N),
            ("limit_margin", 1),
        ],  # fmt: skip
        ["adaptive"],
    )
