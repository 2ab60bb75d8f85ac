"""Controller gains: Table I of the paper (theory §8) as presets, and expansion of
per-component-kind values to any team.

Kinds (case A): ``load_pos`` (the 3 position rows), ``phi``, ``theta``, ``psi`` (attitude rows),
``ee_xy`` and ``ee_z`` (each arm's grasp-point rows). Case B: ``load_pos``, ``phi``, ``theta``,
``psi`` and, for Gamma_7, ``joint`` (every joint but each arm's last) and ``last_joint``, or an
explicit per-joint list ``joints``. Adaptive gains: ``d_force``, ``d_moment`` (the rows of d, per
arm) and ``delta`` (per joint), for both Gamma_d and sigma.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..geometry import Array

# The null-space posture task of redundant arms (coopmanip.control.rigid_grasp): the
# acceleration d0 = K_p (q_nom - q) - K_d dq projected into each arm's dynamically consistent null
# space, critically damped at 5 rad/s (a 0.2 s time constant, slow beside the load loop).
POSTURE_KP_PER_S2 = 25.0
POSTURE_KD_PER_S = 10.0

TABLE_I_A: dict[str, dict[str, float]] = {
    "G1": {"load_pos": 0.5, "phi": 1.5, "theta": 0.5, "psi": 0.6, "ee_xy": 0.4, "ee_z": 0.6},
    "G2": {"load_pos": 30.0, "phi": 120.0, "theta": 42.0, "psi": 160.0, "ee_xy": 9.0, "ee_z": 18.0},
    "G3": {"load_pos": 6.0, "phi": 6.0, "theta": 6.0, "psi": 0.8, "ee_xy": 4.0, "ee_z": 4.0},
    "Gamma_d": {"d_force": 0.01, "d_moment": 0.01, "delta": 0.12},
    "sigma": {"d_force": 0.6, "d_moment": 2.4, "delta": 1.4},
}
TABLE_I_B: dict[str, dict[str, float]] = {
    "G4": {"load_pos": 0.5, "phi": 0.8, "theta": 1.3, "psi": 0.3},
    "G5": {"load_pos": 30.0, "phi": 66.0, "theta": 102.0, "psi": 72.0},
    "G6": {"load_pos": 6.0, "phi": 3.3, "theta": 5.1, "psi": 0.4},
    "G7": {"joint": 60.5, "last_joint": 300.0},
    "Gamma_d": {"d_force": 0.01, "d_moment": 0.01, "delta": 0.02},
    "sigma": {"d_force": 3.0, "d_moment": 3.0, "delta": 150.0},
}


def _num(field: str, v: object, *, positive: bool) -> float:
    try:
        x = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(field, v, "a number") from None
    if not np.isfinite(x) or (x <= 0 if positive else x < 0):
        raise ConfigError(field, v, "finite and " + ("> 0" if positive else ">= 0"))
    return x


def _get(table: Mapping[str, object], name: str, key: str, *, positive: bool) -> float:
    if key not in table:
        raise ConfigError(f"gains.{name}", dict(table), f"missing component '{key}'")
    return _num(f"gains.{name}.{key}", table[key], positive=positive)


def _check_keys(name: str, table: Mapping[str, object], allowed: set[str]) -> None:
    extra = set(table) - allowed
    if extra:
        raise ConfigError(
            f"gains.{name}", sorted(extra), f"unknown component(s); allowed: {sorted(allowed)}"
        )


def _load_rows(name: str, t: Mapping[str, object]) -> Array:
    p = _get(t, name, "load_pos", positive=True)
    return np.array([p, p, p] + [_get(t, name, k, positive=True) for k in ("phi", "theta", "psi")])


def _adaptive(name: str, t: Mapping[str, object], n: int, N: int, *, positive: bool) -> Array:
    _check_keys(name, t, {"d_force", "d_moment", "delta"})
    f = _get(t, name, "d_force", positive=positive)
    m = _get(t, name, "d_moment", positive=positive)
    dl = _get(t, name, "delta", positive=positive)
    return np.concatenate([np.tile([f, f, f, m, m, m], n), np.full(N, dl)])


@dataclass(frozen=True)
class GainsA:
    """Case A gains, diagonals. G1, G2, G3: (S,) with S = 6 + 3n. Gamma_d, sigma: (6n+N,)."""

    G1: Array
    G2: Array
    G3: Array
    Gamma_d: Array
    sigma: Array

    @staticmethod
    def from_kinds(table: Mapping[str, Mapping[str, object]], n: int, N: int) -> GainsA:
        _check_keys("", table, {"G1", "G2", "G3", "Gamma_d", "sigma"})
        rows = {}
        for g in ("G1", "G2", "G3"):
            t = table.get(g)
            if t is None:
                raise ConfigError("gains", sorted(table), f"missing {g}")
            _check_keys(g, t, {"load_pos", "phi", "theta", "psi", "ee_xy", "ee_z"})
            xy, z = _get(t, g, "ee_xy", positive=True), _get(t, g, "ee_z", positive=True)
            rows[g] = np.concatenate([_load_rows(g, t), np.tile([xy, xy, z], n)])
        return GainsA(
            rows["G1"],
            rows["G2"],
            rows["G3"],
            _adaptive("Gamma_d", table.get("Gamma_d", {}), n, N, positive=True),
            _adaptive("sigma", table.get("sigma", {}), n, N, positive=False),
        )

    def check(self, n: int, N: int) -> None:
        _check_shapes(
            self,
            {
                "G1": 6 + 3 * n,
                "G2": 6 + 3 * n,
                "G3": 6 + 3 * n,
                "Gamma_d": 6 * n + N,
                "sigma": 6 * n + N,
            },
        )


@dataclass(frozen=True)
class GainsB:
    """Case B gains, diagonals. G4, G5, G6: (6,). G7: (N,). Gamma_d, sigma: (6n+N,)."""

    G4: Array
    G5: Array
    G6: Array
    G7: Array
    Gamma_d: Array
    sigma: Array

    @staticmethod
    def from_kinds(
        table: Mapping[str, Mapping[str, object]], n: int, arm_dofs: Sequence[int]
    ) -> GainsB:
        _check_keys("", table, {"G4", "G5", "G6", "G7", "Gamma_d", "sigma"})
        N = int(sum(arm_dofs))
        rows = {}
        for g in ("G4", "G5", "G6"):
            t = table.get(g)
            if t is None:
                raise ConfigError("gains", sorted(table), f"missing {g}")
            _check_keys(g, t, {"load_pos", "phi", "theta", "psi"})
            rows[g] = _load_rows(g, t)
        t7 = table.get("G7")
        if t7 is None:
            raise ConfigError("gains", sorted(table), "missing G7")
        _check_keys("G7", t7, {"joint", "last_joint", "joints"})
        if "joints" in t7:
            joints: Any = t7["joints"]
            vals = np.array(
                [_num(f"gains.G7.joints[{k}]", v, positive=True) for k, v in enumerate(joints)]
            )
            if vals.shape != (N,):
                raise ConfigError("gains.G7.joints", t7["joints"], f"{N} values (one per joint)")
            G7 = vals
        else:
            j, last = (
                _get(t7, "G7", "joint", positive=True),
                _get(t7, "G7", "last_joint", positive=True),
            )
            G7 = np.concatenate([[j] * (k - 1) + [last] for k in arm_dofs])
        return GainsB(
            rows["G4"],
            rows["G5"],
            rows["G6"],
            G7,
            _adaptive("Gamma_d", table.get("Gamma_d", {}), n, N, positive=True),
            _adaptive("sigma", table.get("sigma", {}), n, N, positive=False),
        )

    def check(self, n: int, N: int) -> None:
        _check_shapes(
            self, {"G4": 6, "G5": 6, "G6": 6, "G7": N, "Gamma_d": 6 * n + N, "sigma": 6 * n + N}
        )


def _check_shapes(g: object, shapes: dict[str, int]) -> None:
    for name, size in shapes.items():
        v = np.asarray(getattr(g, name))
        if v.shape != (size,):
            raise ConfigError(f"gains.{name}", v.shape, f"shape ({size},) for this team")
        if not np.isfinite(v).all():
            raise ConfigError(f"gains.{name}", v.tolist(), "finite values")
        if name == "sigma":
            if (v < 0).any():
                raise ConfigError(f"gains.{name}", v.tolist(), "non-negative values")
        elif (v <= 0).any():
            raise ConfigError(f"gains.{name}", v.tolist(), "positive values")


def backstepping_diagonals(Ga: Array, Gb: Array, Gc: Array) -> tuple[Array, ...]:
    """Diagonals of the three blocks of Gamma and the first two of Gamma_a (theory §4),
    for diagonal gains (Ga, Gb, Gc) = (G1, G2, G3) in case A or (G4, G5, G6) in case B:
    K_I = Ga + Gc Gb Ga + Gc, K_P = Gb Ga + Gc Ga + Gc Gb + 2, K_D = Ga + Gb + Gc,
    A_I = Gb Ga + 1, A_P = Ga + Gb. Returns (K_I, K_P, K_D, A_I, A_P)."""
    return (
        Ga + Gc * Gb * Ga + Gc,
        Gb * Ga + Gc * Ga + Gc * Gb + 2.0,
        Ga + Gb + Gc,
        Gb * Ga + 1.0,
        Ga + Gb,
    )


def paper_gains_a(n: int, N: int) -> GainsA:
    return GainsA.from_kinds(TABLE_I_A, n, N)


def paper_gains_b(n: int, arm_dofs: Sequence[int]) -> GainsB:
    return GainsB.from_kinds(TABLE_I_B, n, arm_dofs)


def merged_table(
    table: dict[str, dict[str, Any]], user: dict[str, dict[str, Any]] | None
) -> dict[str, dict[str, Any]]:
    """A gain table (TABLE_I_A / TABLE_I_B) with a scenario's overrides per component kind."""
    import copy

    out = copy.deepcopy(table)
    for k, v in (user or {}).items():
        out[k] = {**out.get(k, {}), **v}
    return out
