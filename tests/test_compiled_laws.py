"""Every controller kind of the registry: its compiled law (the kernel and record it hands the
compiled loop) against its own Python evaluate, at random states, for its defaults and for
each of its bool and Literal options set away from the default in turn (generated from the
registry and the config models: a new kind or option is in the table the day it is added); and
the same law bit for bit when its model record carries the rigid-chain terms."""

import typing

import numpy as np
import pytest
from pydantic import ValidationError

from coopmanip.control.allocation import WithAllocation
from coopmanip.control.base import ControllerInternal
from coopmanip.control.compiled_law import model_quantities
from coopmanip.control.reference import Sinusoid
from coopmanip.control.registry import CONTROLLER_KINDS

from .conftest import random_state


def option_rows() -> list[tuple[str, dict]]:
    rows = []
    for kind, model in sorted(CONTROLLER_KINDS.items()):
        rows.append((kind, {}))
        for name, f in model.model_fields.items():
            if name == "kind" or name in WithAllocation.model_fields:
                continue
            ann = f.annotation
            if ann is bool:
                values = [not f.default]
            elif typing.get_origin(ann) is typing.Literal:
                values = [v for v in typing.get_args(ann) if v != f.default]
            else:
                continue
            for v in values:
                try:
                    model(**{name: v})
                except ValidationError:
                    continue  # (does not apply alone: refused at load, tested there)
                rows.append((kind, {name: v}))
    return rows


ROWS = option_rows()


def test_the_table_holds_every_kind():
    assert {k for k, _ in ROWS} == set(CONTROLLER_KINDS) and len(ROWS) >= 2 * len(CONTROLLER_KINDS)


@pytest.mark.parametrize(
    "kind,options",
    ROWS,
    ids=[f"{k}-" + ",".join(f"{a}={b}" for a, b in o.items()) for k, o in ROWS],
)
def test_every_compiled_law_equals_its_controller(any_arms, kind, options):
    team = any_arms
    ref = Sinusoid.create(
        np.r_[team.spec.load_position0_m, 0, 0, 0], [0.05] * 3 + [0.1] * 3, 5.0, 0.4, 1.0
    )
    model = CONTROLLER_KINDS[kind]
    ctrl = model(**options).build(team.model, ref)
    rng = np.random.default_rng(7)
    ctrl.start(random_state(team, rng))
    law = ctrl.compiled_law()
    if law is None:
        pytest.skip(f"{kind} {options}: {ctrl.no_compiled_form()}")
    tm = team.model
    for _ in range(5):
        s = random_state(team, rng)
        q = tm.update(s)
        internal = ControllerInternal(
            rng.normal(size=ctrl.integral_size) * 0.02, rng.normal(size=ctrl.estimate_size) * 0.1
        )
        t = rng.uniform(0, 10)
        cmd, _, du = ctrl.evaluate(s, t, internal.copy(), q)
        xr, dxr, ddxr = ref(t)
        m = model_quantities(tm, s, q)
        u, du_c, e_P, e_D, z1, z2, uh = law.kernel(
            m, xr, dxr, ddxr, internal.e_I.copy(), internal.u_hat.copy(), law.params
        )
        scale = max(1.0, np.abs(cmd.u_c).max())
        assert np.abs(u - cmd.u_c).max() <= 1e-10 * scale, (kind, options)
        assert np.abs(du_c - du).max() <= 1e-10 * max(1.0, np.abs(du).max()), (kind, options)
        S = ctrl.integral_size
        np.testing.assert_allclose(e_P[:S], cmd.terms.e_P[:S], atol=1e-12)
        np.testing.assert_allclose(e_D[:S], cmd.terms.e_D[:S], atol=1e-12)
        np.testing.assert_allclose(z1[:S], cmd.terms.z1[:S], atol=1e-12)
        np.testing.assert_allclose(z2[:S], cmd.terms.z2[:S], atol=1e-12)
        np.testing.assert_allclose(uh, cmd.u_hat, atol=1e-15)
        # the record with the rigid-chain terms (as the compiled loop builds it for the observed
        # and fused layers; a law may read them instead of solving again): bit for bit the same
        mt = model_quantities(tm, s, q, terms=True)
        assert mt.A.shape == (6, tm.N)
        again = law.kernel(
            mt, xr, dxr, ddxr, internal.e_I.copy(), internal.u_hat.copy(), law.params
        )
        for a, b in zip((u, du_c, e_P, e_D, z1, z2, uh), again, strict=True):
            assert np.array_equal(a, b), (kind, options)
