"""A run folder (what ``coopmanip run`` or ``agents`` writes) read through its guards: the log
whole and consistent with its own meta (:meth:`RunLog.check`), holding the series the reader
draws, and the metrics.json and scenario.yaml beside it consistent with the log (a log of 2 arms
beside a scenario of 3 is refused here, not met as a linear-algebra error deep inside a figure).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import CoopmanipError, SavedFileError
from ..runlog import RunLog
from ..saved import NUM, check_shape, read_json

#: what every reader takes from a log's meta
META = {"n_arms": int, "n_joints": int, "control_period_s": NUM, "r_b": [[NUM]]}
#: what readers take from it where it is there
META_OPTIONAL = {"fault_joints": [int], "saturations": [[NUM]], "arm_starts": [int]}
#: what a report reads of metrics.json
METRICS = {"diverged": bool, "windows": dict}


@dataclass
class RunFolder:
    """A run's saved files: the log, and metrics and scenario where they were asked for."""

    path: Path
    log: RunLog
    metrics: dict[str, Any] | None = None
    scenario: Any = None  # a coopmanip.scenario.Scenario


def read_run(
    folder: str | Path,
    series: tuple[str, ...],
    reader: str,
    *,
    metrics: bool = False,
    scenario: bool = False,
) -> RunFolder:
    """The folder's log.npz with the named series (``reader`` names who needs them), its
    metrics.json and scenario.yaml if asked; SavedFileError for anything cut, foreign or
    inconsistent. A scenario.yaml beside the log is checked whenever it is there."""
    d = Path(folder)
    log_path = d / "log.npz"
    log = RunLog.load(log_path)
    check_shape(log.meta, META, f"{log_path} (its meta)")
    if len(log.meta["r_b"]) != log.meta["n_arms"]:
        raise SavedFileError(
            f"{log_path}: its meta has {len(log.meta['r_b'])} grasp offsets r_b for "
            f"n_arms = {log.meta['n_arms']}"
        )
    for key, shape in META_OPTIONAL.items():
        if key in log.meta:
            check_shape(log.meta[key], shape, f"{log_path} (its meta).{key}")
    named = [*log.meta.get("fault_joints", []), *(s[0] for s in log.meta.get("saturations", []))]
    joints = [k for k in named if not 0 <= k < log.meta["n_joints"]]
    if joints:
        raise SavedFileError(
            f"{log_path}: its meta names fault or saturated joints {joints} of a team of "
            f"{log.meta['n_joints']} joints"
        )
    log.require(series, reader, log_path)
    out = RunFolder(d, log)
    if metrics:
        out.metrics = read_json(d / "metrics.json", METRICS, "a run's metrics.json")
        if out.metrics.get("scenario", log.meta.get("scenario")) != log.meta.get("scenario"):
            raise SavedFileError(
                f"{d / 'metrics.json'}: of scenario {out.metrics.get('scenario')!r}, the log "
                f"beside it of {log.meta.get('scenario')!r} (files of two runs)"
            )
    sc_path = d / "scenario.yaml"
    if scenario or sc_path.is_file():
        from ..scenario.schema import load_scenario

        if not sc_path.is_file():
            raise SavedFileError(f"{sc_path}: no such file ({reader} needs the run's scenario)")
        try:
            sc = load_scenario(sc_path)
        except CoopmanipError as exc:
            raise SavedFileError(f"{sc_path}: not the run's scenario ({exc})") from None
        _consistent(log, sc, log_path, sc_path)
        out.scenario = sc
    return out


def _consistent(log: RunLog, sc: Any, log_path: Path, sc_path: Path) -> None:
    m = log.meta
    facts = [
        ("arms", m["n_arms"], len(sc.team.arms)),
        ("scenario name", m.get("scenario", sc.name), sc.name),
        ("control period [s]", m["control_period_s"], sc.control_period_s),
    ]
    for what, in_log, in_sc in facts:
        if in_log != in_sc:
            raise SavedFileError(
                f"{log_path} and {sc_path} are not of one run: {what} {in_log!r} in the log, "
                f"{in_sc!r} in the scenario"
            )
    t = log["t"]
    if len(t) and t[-1] > sc.duration_s + sc.control_period_s:
        raise SavedFileError(
            f"{log_path} runs to {t[-1]:.3f} s, its scenario {sc_path} lasts {sc.duration_s} s "
            "(files of two runs)"
        )
