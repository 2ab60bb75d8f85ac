"""What a result was computed with besides the package's own code: the versions of the libraries
that compute a run (the plant, the model, the robot models, the compiler of the kernels, the QP
solver, the IK) and of Python.

They matter: the same commit on two installs that differed in these gave fault-campaign rows
whose RMS error moved by up to a third on single draws (MuJoCo's solver and numba's code differ
in the last bits, and a marginal run amplifies that). So every run key
(coopmanip.experiments.resume) includes them, a resume never reuses a result computed under
other versions, and metrics.json, campaign rows and the bench record them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
from importlib import metadata

# the distributions whose code computes a run (their PyPI names)
DEPENDENCIES = (
    "numpy",
    "scipy",
    "numba",
    "llvmlite",
    "mujoco",
    "pin",
    "eigenpy",
    "example-robot-data",
    "pin-pink",
    "daqp",
    "qpsolvers",
    "proxsuite",
)


@functools.lru_cache(maxsize=1)
def dependency_versions() -> dict[str, str]:
    """{distribution: version} for Python and DEPENDENCIES ("absent" for one not installed)."""
    out = {"python": platform.python_version()}
    for name in DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def versions_hash(versions: dict[str, str] | None = None) -> str:
    """A short hash (12 hex) of ``versions`` (default: this install's)."""
    v = dependency_versions() if versions is None else versions
    return hashlib.sha256(json.dumps(v, sort_keys=True).encode()).hexdigest()[:12]


def describe(versions: dict[str, str] | None = None) -> str:
    """One line: "python 3.11.9, numpy 2.4.6, ..." (default: this install's)."""
    v = dependency_versions() if versions is None else versions
    return ", ".join(f"{k} {val}" for k, val in v.items())
