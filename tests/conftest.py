"""Shared fixtures: real team models (IK solved once per session)."""

from __future__ import annotations

import atexit
import gc
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# a test process's exit skips the interpreter's last walk of every object for cycles, as the
# command line's does (coopmanip.cli.main): about a second a process, each mutant's included
atexit.register(gc.freeze)

from coopmanip.model.arms import builtin_arm  # noqa: E402
from coopmanip.model.ik import solve_initial_configuration  # noqa: E402
from coopmanip.model.scenes import paper_load, paper_team, ring_team  # noqa: E402
from coopmanip.model.team import TeamModel, TeamState  # noqa: E402


class Team:
    def __init__(self, spec):
        self.spec = spec
        self.model = TeamModel(spec)
        self.ik = solve_initial_configuration(self.model)
        self.q0 = self.ik.q
        self.model.q_nominal = self.q0.copy()  # as the builder sets it


@pytest.fixture(scope="session")
def paper():
    return Team(paper_team())


@pytest.fixture(scope="session")
def trio():
    j = builtin_arm("jaco2")
    return Team(ring_team([j, j, j], paper_load()))


@pytest.fixture(scope="session")
def mixed():
    return Team(ring_team([builtin_arm("ur5"), builtin_arm("jaco2")], paper_load()))


@pytest.fixture(scope="session")
def panda():
    """Two 7-DoF Pandas (redundant arms) across the paper's load."""
    p = builtin_arm("panda")
    return Team(ring_team([p, p], paper_load(), base_radius_m=0.65, load_height_m=0.6))


@pytest.fixture(scope="session", params=["paper", "trio", "mixed"])
def any_team(request):
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="session", params=["paper", "trio", "mixed", "panda"])
def any_arms(request):
    """Every 6-DoF team of any_team and a redundant one (two 7-DoF Pandas)."""
    return request.getfixturevalue(request.param)


def random_state(team: Team, rng: np.random.Generator, spread: float = 0.3) -> TeamState:
    """A random but well-conditioned state near the initial configuration."""
    N = team.model.N
    return TeamState(
        q=team.q0 + rng.normal(scale=spread, size=N),
        dq=rng.normal(scale=1.0, size=N),
        p_L=np.asarray(team.spec.load_position0_m) + rng.normal(scale=0.05, size=3),
        eta_L=rng.uniform(-0.5, 0.5, size=3),
        v_L=rng.normal(scale=0.5, size=6),
    )


# the files whose tests run whole command lines, campaigns and agents (most of a cold run's
# compiling, and the longest single tests) go first: a long test the scheduler hands out last
# keeps one worker busy while the other has nothing left to do
FIRST = ("test_faults_distributed.py", "test_agents.py", "test_beyond.py", "test_campaign.py",
         "test_published.py", "test_compiled.py", "test_tune.py", "test_report.py")  # fmt: skip


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda it: rank.get(it.path.name, len(FIRST)))
