"""A child of ``coopmanip agents`` dies with its parent, even one killed with SIGKILL.

The parent passes its pid in PARENT_ENV; the child, first thing after exec, asks the kernel
for SIGKILL when its parent dies (prctl PR_SET_PDEATHSIG, Linux) and then checks that the
parent is still the one that started it (it may have died between the fork and the prctl).
Done after exec, not in a ``preexec_fn`` between fork and exec: Python code there, in a
parent with threads (numpy's BLAS, a compiler's), can deadlock on a lock another thread held
at the fork (the subprocess documentation's warning), and the parent then waits for an exec
that never comes.
"""

from __future__ import annotations

import os
import signal
import sys

PARENT_ENV = "COOPMANIP_PARENT_PID"
PR_SET_PDEATHSIG = 1


def child_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` with this process named as the parent a child must not outlive."""
    return dict(env, **{PARENT_ENV: str(os.getpid())})


def hold_on() -> None:
    """In a child started with child_env: die with the parent (module docstring). Elsewhere
    (a user's own `coopmanip agent`, no PARENT_ENV) nothing."""
    parent = os.environ.pop(PARENT_ENV, None)
    if parent is None or not parent.isdigit():
        return
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != int(parent):  # the parent died before the prctl: so do we
        os._exit(1)
