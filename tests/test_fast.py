"""The compiled fast paths against the readable reference implementations."""

import ast
from pathlib import Path

import numpy as np
import pytest

from coopmanip.control.fast import grasp_point_reference_kernel
from coopmanip.control.framework.controller import ControllerInternal
from coopmanip.control.reference import Sinusoid, grasp_point_reference
from coopmanip.geometry import rpy_rate_matrix, rpy_rate_matrix_dot, rpy_to_matrix
from coopmanip.plant.base import PlantInput
from coopmanip.plant.mujoco_plant import MujocoPlant

from .conftest import random_state


def law_option_table() -> list[dict]:
    """Every option of the framework's law, one at a time from the defaults, in each case where
    it applies, generated from FrameworkConfig's fields (a new option joins the table the day
    it is added): Literal and bool fields take each of their values, non-negative numbers 0 and
    a positive one; the allocation layer's keys (and its friction compensation's) are not the
    law's and are left out."""
    import typing

    from pydantic import ValidationError

    from coopmanip.control.allocation import WithAllocation
    from coopmanip.control.framework.controller import FrameworkConfig

    skip = {"kind", "case", "gains_a", "gains_b"}
    rows: list[dict] = []
    for case in typing.get_args(FrameworkConfig.model_fields["case"].annotation):
        rows.append({"case": case})
        for name, f in FrameworkConfig.model_fields.items():
            if name in skip or name in WithAllocation.model_fields:
                continue
            ann = f.annotation
            if typing.get_origin(ann) is typing.Literal:
                values = list(typing.get_args(ann))
            elif ann is bool:
                values = [True, False]
            elif ann is float:
                values = [0.0, 2.5]
            else:
                raise AssertionError(f"no test values for the option {name} ({ann})")
            for v in values:
                if v == f.default:
                    continue
                try:
                    FrameworkConfig(case=case, **{name: v})
                except ValidationError:
                    continue  # does not apply to this case (a load-time error, tested there)
                rows.append({"case": case, name: v})
    return rows


LAW_OPTIONS = law_option_table()


def test_the_option_table_covers_every_option():
    names = {k for row in LAW_OPTIONS for k in row}
    assert {"feedforward", "null_space_damping", "adaptive", "gamma_d_reading"} <= names
    assert "disturbance_map" in names and len(LAW_OPTIONS) >= 10


def assert_fast_matches_readable(team, options, rng, samples=6, rtol=1e-10):
    """The law built from ``options`` in its fast form (compiled block kernels, the compiled
    loop's too) against its readable form (the theory's dense matrices) at random states."""
    from coopmanip.control.framework.controller import FrameworkConfig

    ref = Sinusoid.create(
        np.r_[team.spec.load_position0_m, 0, 0, 0], [0.05] * 3 + [0.1] * 3, 5.0, 0.4, 1.0
    )
    cfg = FrameworkConfig(**options)
    fast = cfg.build(team.model, ref)
    slow = cfg.build(team.model, ref)
    slow.implementation = "reference"
    for _ in range(samples):
        s = random_state(team, rng)
        internal = ControllerInternal(
            rng.normal(size=fast.integral_size) * 0.02,
            rng.normal(size=6 * team.model.n + team.model.N),
        )
        t = rng.uniform(0, 10)
        a, dIa, dua = fast.evaluate(s, t, internal)
        b, dIb, dub = slow.evaluate(s, t, internal)
        scale = max(1.0, np.abs(b.u_c).max())
        assert np.abs(a.u_c - b.u_c).max() < rtol * scale, options
        assert np.abs(dua - dub).max() < rtol * max(1.0, np.abs(dub).max()), options
        for name in ("e_P", "e_D", "z1", "z2", "e"):
            np.testing.assert_allclose(getattr(a.terms, name), getattr(b.terms, name), atol=1e-12)
        np.testing.assert_allclose(dIa, dIb, atol=0)
        assert a.lyapunov == pytest.approx(b.lyapunov, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(
    "options", LAW_OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items())
)
def test_fast_law_equals_reference(any_team, options):
    assert_fast_matches_readable(any_team, options, np.random.default_rng(40))


def test_grasp_point_reference_kernel():
    rng = np.random.default_rng(41)
    r_b = rng.normal(size=(4, 3)) * 0.2
    for _ in range(20):
        x, dx, ddx = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        x[4] = np.clip(x[4], -1.2, 1.2)
        for u, v in zip(
            grasp_point_reference_kernel(x, dx, ddx, r_b),
            grasp_point_reference(x, dx, ddx, r_b),
            strict=True,
        ):
            np.testing.assert_allclose(u, v, atol=1e-12)


def test_model_update_load_terms_match_geometry(paper):
    rng = np.random.default_rng(42)
    for _ in range(10):
        s = random_state(paper, rng)
        q = paper.model.update(s)
        np.testing.assert_allclose(q.R_L, rpy_to_matrix(s.eta_L), atol=1e-14)
        np.testing.assert_allclose(q.T, rpy_rate_matrix(s.eta_L), atol=1e-14)
        np.testing.assert_allclose(q.T_inv @ q.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(q.dT, rpy_rate_matrix_dot(s.eta_L, q.deta), atol=1e-12)
        np.testing.assert_allclose(q.B, q.B.T, atol=0)


def test_weld_residuals_match_exact_site_geometry(paper):
    """The efc_pos-based weld violation agrees with the site-to-site geometry of the same
    state (mj_forward), to first order in the (micrometre-scale) residual."""
    plant = MujocoPlant(paper.model, paper.q0)
    rng = np.random.default_rng(43)
    amp = rng.uniform(2, 6, size=12)
    import mujoco

    worst_p, worst_a, seen = 0.0, 0.0, 0.0
    for k in range(400):
        s = plant.measure()
        q = paper.model.update(s)
        tau = q.b_R + q.J.T @ q.G_pinv @ q.b_L + amp * np.sin(12.0 * k * 1e-3)
        plant.step(PlantInput(tau))
        if k % 40 == 39:
            mujoco.mj_forward(plant.model, plant.data)
            (p1, a1), (p2, a2) = plant.weld_violation(), plant.weld_violation_exact()
            seen = max(seen, p2.max())
            worst_p = max(worst_p, np.abs(p1 - p2).max() / max(p2.max(), 1e-12))
            worst_a = max(worst_a, np.abs(a1 - a2).max() / max(a2.max(), 1e-12))
    assert seen > 1e-8  # the welds were loaded
    assert worst_p < 1e-6 and worst_a < 1e-3


SRC = Path(__file__).resolve().parents[1] / "src" / "coopmanip"


def _imports(folder: str) -> set[str]:
    out = set()
    for f in (SRC / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                out.add(("." * node.level) + (node.module or ""))
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names)
    return out


def test_architecture_import_rules():
    """control/ never imports the plant or mujoco; plant/ and model/ never import control/
    (the whole layer contract is import-linter's, in pyproject.toml, run by .ci/run)."""
    ctrl = _imports("control")
    assert not any("plant" in m or m.startswith("mujoco") for m in ctrl), ctrl
    for folder in ("plant", "model"):
        assert not any("control" in m for m in _imports(folder)), folder


def test_compiled_sinusoid_equals_numpy():
    ref = Sinusoid.create(
        np.arange(6) * 0.1,
        [0.05, 0.04, 0.03, 0.1, 0.08, 0.06],
        [5, 4, 3, 6, 7, 8],
        [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        1.3,
    )
    for t in np.linspace(-0.5, 9.0, 77):
        for a, b in zip(ref(t), ref.reference_numpy(t), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-14)
