"""``coopmanip tune``: gains tuned with Optuna against a scenario (with its disturbances).

A study searches named fields of the scenario (``--param key=low:high[:log]``, dotted paths as
``--set`` takes them; by default a space per controller kind, :data:`DEFAULT_SPACES`). Each
trial runs the scenario with the sampled values; its objective is the worst window's RMS load
position error [m] (attitude recorded beside it); a diverged trial is pruned and recorded
(user attribute ``diverged``). The study lives in a database: SQLite in the output folder by
default, or any SQLAlchemy URL (``--storage``), so that several processes, on one machine or
many, work on one study (same ``--study`` name and storage; Optuna's own locking). The study
is readable by optuna-dashboard (``optuna-dashboard sqlite:///D/study.db``).

Outputs: ``best_gains.yaml`` (the best trial's fields, dotted paths to values, which
``coopmanip run SCENARIO --gains FILE`` applies as ``--set`` does), ``history.csv`` (every
trial: number, state, objective, attitude, parameters) and ``history.png``.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError

from ..config import Strict, config_error
from ..errors import ConfigError
from ..io import load_yaml, write_text_atomic
from ..saved import read_text
from ..scenario.schema import load_scenario

#: the default search space per controller (dotted field: (low, high, log))
DEFAULT_SPACES: dict[str, dict[str, tuple[float, float, bool]]] = {
    "framework-b": {
        "controller.gains_b.G7.joint": (0.1, 300.0, True),
        "controller.gains_b.G7.last_joint": (0.1, 300.0, True),
        "controller.gains_b.G5.load_pos": (5.0, 100.0, True),
        "controller.gains_b.G4.load_pos": (0.1, 3.0, True),
    },
    "framework-a": {
        "controller.gains_a.G2.load_pos": (5.0, 100.0, True),
        "controller.gains_a.G3.load_pos": (1.0, 20.0, True),
        "controller.gains_a.G2.ee_xy": (1.0, 50.0, True),
        "controller.gains_a.G2.ee_z": (1.0, 50.0, True),
    },
    "rigid_chain": {
        "controller.gamma_w.0": (100.0, 20000.0, True),
        "controller.gamma_w.3": (0.3, 20.0, True),
        "controller.dead_zone": (1e-5, 1e-3, True),
        "controller.prediction_rate": (10.0, 400.0, True),
        "controller.observer_bandwidth": (10.0, 300.0, True),
    },
}


def parse_params(specs: list[str]) -> dict[str, tuple[float, float, bool]]:
    """["key=low:high[:log]", ...] -> {key: (low, high, log)}."""
    out: dict[str, tuple[float, float, bool]] = {}
    for spec in specs:
        key, sep, rng = spec.partition("=")
        parts = rng.split(":")
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except (ValueError, IndexError):
            raise ConfigError("--param", spec, "key=low:high[:log], e.g. a.b=0.1:10:log") from None
        log = len(parts) > 2 and parts[2] == "log"
        if not (sep and key.strip() and math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError("--param", spec, "key=low:high with low < high, finite")
        if log and lo <= 0:
            raise ConfigError("--param", spec, "a log range needs low > 0")
        out[key.strip()] = (lo, hi, log)
    return out


def default_space(
    scenario: str, overrides: tuple[str, ...]
) -> dict[str, tuple[float, float, bool]]:
    sc = load_scenario(scenario, list(overrides))
    kind = sc.controller.kind
    name = f"{kind}-{sc.controller.case}" if kind == "framework" else kind  # type: ignore[union-attr]
    if name not in DEFAULT_SPACES:
        raise ConfigError(
            "--param", "(none)", f"parameters to tune: no default space for {name}; give --param"
        )
    return DEFAULT_SPACES[name]


def gain_lines(
    params: dict[str, float], scenario: str, base: list[str] | tuple[str, ...]
) -> list[str]:
    """--set lines for the values of params, dotted fields of the scenario with the base
    overrides applied; list items (gamma_w.0) are set inside the full list (the base's), a
    group's first index setting the whole group (force rows 0-2, moment rows 3-5 of a 6-list).
    A field that does not exist, or a list index out of range, is a ConfigError naming it."""
    out: list[str] = []
    lists: dict[str, dict[int, float]] = {}
    for k, v in params.items():
        head, _, last = k.rpartition(".")
        if last.isdigit():
            lists.setdefault(head, {})[int(last)] = v
        else:
            out.append(f"{k}={v!r}")
    if lists:
        data = load_scenario(scenario, [*base, *out]).model_dump(mode="json")
        for head, items in lists.items():
            node: Any = data
            for part in head.split("."):
                try:
                    node = node[int(part)] if isinstance(node, list) else node[part]
                except (KeyError, IndexError, ValueError, TypeError):
                    raise ConfigError(
                        f"{head}.{min(items)}", params[f"{head}.{min(items)}"],
                        f"a field of the scenario's {head.split('.')[0]} block ('{part}' is not)",
                    ) from None  # fmt: skip
            if not isinstance(node, list):
                raise ConfigError(head, node, "a list (an index was given after it)")
            vals = list(node)
            n = len(vals)
            for idx, v in items.items():
                if idx >= n:
                    raise ConfigError(f"{head}.{idx}", v, f"an index below {n} ({head} has {n})")
                group = range(idx, min(idx + 3, n)) if n == 6 and idx in (0, 3) else [idx]
                for j in group:
                    vals[j] = v
            out.append(f"{head}={vals!r}")
    return out


def _overrides(params: dict[str, float], scenario: str, base: tuple[str, ...]) -> list[str]:
    """The base overrides followed by the gain lines of params (one trial's scenario)."""
    return [*base, *gain_lines(params, scenario, base)]


def objective_of(scenario: str, base: tuple[str, ...], params: dict[str, float]) -> dict:
    """Run one trial's scenario; (objective, attitude, diverged)."""
    from .job import run_scenario

    sc = load_scenario(scenario, _overrides(params, scenario, base))
    _, m = run_scenario(sc, None, figure=False)
    if m["diverged"]:
        return {"diverged": True, "objective": math.inf, "attitude": math.inf}
    w = m["windows"].values()
    return {
        "diverged": False,
        "objective": max(v["rms_pos_error_m"] for v in w),
        "attitude": max(v["rms_att_error_rad"] for v in w),
    }


#: every running trial beats this often [s]; a trial whose process died (killed, a lost machine)
#: misses its beats and is marked FAIL by the next trial any process of the study starts after
#: GRACE_S (Optuna's heartbeat), so a kill leaves no trial RUNNING for ever
HEARTBEAT_S = 2
GRACE_S = 6


def study_settings(scenario: str, overrides: tuple[str, ...], space: dict[str, Any]) -> str:
    """What a study optimises, as one hash: the resolved scenario (its content, not its name
    or path), the search space and the objective. Two processes, or a resume, share a study
    only under the same settings."""
    import hashlib
    import json

    text = json.dumps(
        {
            "scenario": load_scenario(scenario, list(overrides)).model_dump(mode="json"),
            "space": {k: list(v) for k, v in sorted(space.items())},
            "objective": "worst window RMS load position error [m]",
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _claim_study(study: Any, settings: str, name: str) -> None:
    """Mark a new study with its settings; refuse one that holds trials of other settings."""
    have = study.user_attrs.get("settings")
    if have is None and not study.trials:
        study.set_user_attr("settings", settings)
    elif have != settings:
        why = "other settings" if have else "settings it does not record (an older study)"
        raise ConfigError(
            "--study",
            name,
            f"a study of these settings: this one holds trials of {why} (another scenario, "
            "--set or --param); choose another --study name or --out",
        )


def _fail_orphans(storage: Any, study: Any) -> list[int]:
    """Mark FAIL the RUNNING trials that never beat and began over GRACE_S ago: a process
    killed between creating a trial and its first heartbeat (Optuna's own check only fails
    trials whose heartbeat went stale). Returns their numbers."""
    import datetime

    from optuna.storages._rdb import models
    from optuna.trial import TrialState

    now = datetime.datetime.now()
    out = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if t.datetime_start is None or (now - t.datetime_start).total_seconds() < GRACE_S:
            continue
        session = storage.scoped_session()
        try:
            beat = session.query(models.TrialHeartbeatModel.trial_id).filter(
                models.TrialHeartbeatModel.trial_id == t._trial_id
            )
            orphan = beat.first() is None
        finally:
            storage.scoped_session.remove()
        if orphan:
            storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
            out.append(t.number)
    return out


def _open_study(url: str, name: str, seed: int | None) -> Any:
    """The study, made if new. Processes that start together race to create the database's
    tables (and the study) and one of them gets an integrity error: it waits and retries; a
    SQLite file also gets a lock timeout long enough for concurrent trials."""
    import time

    import optuna

    kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {}
    last: Exception | None = None
    for attempt in range(10):
        try:
            with warnings.catch_warnings():  # (the heartbeat is "experimental" in Optuna 4)
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                storage = optuna.storages.RDBStorage(
                    url,
                    engine_kwargs=kwargs,
                    heartbeat_interval=HEARTBEAT_S,
                    grace_period=GRACE_S,
                )
            study = optuna.create_study(
                study_name=name,
                storage=storage,
                load_if_exists=True,
                direction="minimize",
                sampler=optuna.samplers.TPESampler(seed=seed),
            )
            _fail_orphans(storage, study)
            return study
        except Exception as exc:  # sqlalchemy's IntegrityError / OperationalError of the race
            last = exc
            time.sleep(0.2 * (attempt + 1))
    raise ConfigError("--storage", url, f"a database the study can be opened in ({last})")


def tune(
    scenario: str,
    trials: int,
    out_dir: str | Path,
    overrides: tuple[str, ...] = (),
    params: dict[str, tuple[float, float, bool]] | None = None,
    storage: str | None = None,
    study_name: str = "coopmanip",
    seed: int | None = 0,
) -> dict[str, Path]:
    """Add ``trials`` trials to the study (made if new); write the outputs."""
    import optuna

    if trials < 1:
        raise ConfigError("--trials", trials, "at least 1")
    space = params or default_space(scenario, overrides)
    for k in space:  # every field must exist and take a number: fail before the first trial
        mid = {k: space[k][0]}
        load_scenario(scenario, _overrides(mid, scenario, overrides))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    url = storage or f"sqlite:///{(out / 'study.db').resolve()}"
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = _open_study(url, study_name, seed)
    _claim_study(study, study_settings(scenario, overrides, space), study_name)

    def objective(trial: optuna.Trial) -> float:
        values = {k: trial.suggest_float(k, lo, hi, log=log) for k, (lo, hi, log) in space.items()}
        r = objective_of(scenario, overrides, values)
        trial.set_user_attr("diverged", r["diverged"])
        trial.set_user_attr("attitude_rad", r["attitude"])
        if r["diverged"]:
            raise optuna.TrialPruned("diverged")
        return float(r["objective"])

    study.optimize(objective, n_trials=trials)
    return write_outputs(study, out, scenario, overrides)


def write_outputs(
    study: Any, out: Path, scenario: str, overrides: tuple[str, ...]
) -> dict[str, Path]:
    import csv
    import io

    import optuna

    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    paths: dict[str, Path] = {}
    if done:
        best = min(done, key=lambda t: t.value)
        gains = {
            "scenario": scenario,
            "overrides": list(overrides),
            "study": study.study_name,
            "objective_m": best.value,
            "trial": best.number,
            "set": dict(best.params),
        }
        paths["best_gains.yaml"] = write_text_atomic(
            out / "best_gains.yaml", yaml.safe_dump(gains, sort_keys=False)
        )
    buf = io.StringIO()
    names = sorted({k for t in study.trials for k in t.params})
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial", "state", "objective_m", "attitude_rad", "diverged", *names])
    for t in study.trials:
        w.writerow([t.number, t.state.name, t.value, t.user_attrs.get("attitude_rad"),
                    t.user_attrs.get("diverged"), *(t.params.get(k) for k in names)])  # fmt: skip
    paths["history.csv"] = write_text_atomic(out / "history.csv", buf.getvalue())
    from ..analysis.figures import tune_figure

    vals = [(t.number, t.value) for t in done]
    paths["history.png"] = tune_figure(vals, out / "history.png")
    return paths


class GainsFile(Strict):
    """best_gains.yaml: what ``tune`` writes and ``run --gains`` reads. ``overrides`` are the
    --set lines the study ran under (the controller kind among them), ``set`` the tuned fields
    (dotted paths, as ``--param`` names them) and their values."""

    scenario: str
    overrides: list[str] = []
    set: dict[str, float] = Field(min_length=1)
    objective_m: float | None = None
    trial: int | None = None
    study: str | None = None


def load_gains(path: str | Path) -> GainsFile:
    p = Path(path)
    if not p.is_file():
        raise ConfigError("--gains", str(path), "a best_gains.yaml written by coopmanip tune")
    try:
        data = load_yaml(read_text(p, "a best_gains.yaml"))
    except yaml.YAMLError as exc:
        raise ConfigError("--gains", str(path), f"valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError("--gains", str(path), "a best_gains.yaml (a mapping with 'set')")
    try:
        return GainsFile.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, data, f"--gains {path}") from None


def gains_overrides(
    path: str | Path, scenario: str | None = None, run_overrides: list[str] | tuple[str, ...] = ()
) -> list[str]:
    """The --set lines of a best_gains.yaml for ``coopmanip run SCENARIO --gains FILE --set
    ...``: the file's overrides (what it was tuned under), then the run's own, then the gains
    (list items resolved against both); a field the run sets itself keeps the run's value."""
    g = load_gains(path)
    base = [*g.overrides, *run_overrides]
    mine = {o.partition("=")[0].strip() for o in run_overrides}
    params = {k: v for k, v in g.set.items() if k not in mine}
    name = scenario or g.scenario
    load_scenario(name, base)  # the run's own settings first: their errors are theirs
    try:
        lines = [*base, *gain_lines(params, name, base)]
        load_scenario(name, lines)
    except ConfigError as exc:
        hint = "" if g.overrides else (
            " (the file records no overrides: were the gains tuned under --set "
            "controller.kind=...? give it to run as well)"
        )  # fmt: skip
        raise ConfigError(
            f"--gains {path}: {exc.field}", exc.value, f"{exc.allowed}{hint}"
        ) from None
    return lines
