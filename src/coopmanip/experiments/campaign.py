"""``coopmanip campaign``: Monte Carlo fault campaigns, how often a controller survives a fault.

A campaign file (YAML; built-ins in ``experiments/campaigns/``) names a base scenario, the
controllers to compare and the distributions of single-joint faults. Draw i (i = 0..runs-1)
comes from ``numpy.random.default_rng([seed, i])``: a fault kind, an arm and a joint (uniform),
an onset and a duration (uniform in their ranges), a level (uniform, as a fraction of that
joint's undisturbed peak demand under that controller: the saturation limit, or the size of a
bias of random sign), a payload scale and a base-radius jitter; on the MuJoCo plant draw i is
also a set of arms (``plant.model_error_seed = s + i``, s the base scenario's seed, 0 unless
given: it matters off exact arms, ``--set plant.realism=lab``, coopmanip.plant.realism).
Every controller runs every draw (paired comparison), so a row is (draw, controller) and any
row can be re-run alone from its seed and index (:func:`run_one`).

Every finished run is saved at once as ``runs/<run key>.json`` (atomically), keyed as every
resumable experiment here (coopmanip.experiments.resume): a kill loses at most the runs in
flight and a resume redoes only what is missing or stale. Then ``results.parquet`` (one row
per run, pyarrow) and ``summary.md`` + figures are made from the saved rows alone.

Success: not diverged and the RMS load position error over the scoring window (from the
onset to the end of the run) below ``success_rms_m``. Summary: per controller and fault kind,
the success rate with a 95 % bootstrap interval, error quantiles; figures: the ECDF of the
error per controller, and the error against the fault level.

Executors: a local process pool (``jobs`` processes), or an existing Dask cluster
(``dask_address``, dask.distributed): the same function, the same rows.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from ..config import Strict
from ..errors import ConfigError
from ..io import write_json_atomic, write_text_atomic
from ..provenance import describe, versions_hash
from ..saved import NUM_OR_NONE, read_parquet
from ..scenario.schema import load_scenario
from .files import builtin_names, load_model_file
from .resume import clean_partials, code_version

FaultKind = Literal["torque_saturation", "joint_failure", "torque_bias"]
FAULT_KINDS: tuple[FaultKind, ...] = ("torque_saturation", "joint_failure", "torque_bias")


class FaultDistribution(Strict):
    """The single-joint faults of a campaign (each draw picks one kind, arm, joint, ...)."""

    kinds: list[FaultKind] = Field(default_factory=lambda: list(FAULT_KINDS), min_length=1)
    onset_s: tuple[float, float] = (2.0, 6.0)
    duration_s: tuple[float, float] = (0.5, 3.0)
    level: tuple[float, float] = Field(
        (0.0, 1.0), description="fraction of the joint's undisturbed peak demand"
    )
    payload_scale: tuple[float, float] = (1.0, 1.0)
    base_jitter_m: float = Field(0.0, ge=0, description="uniform +- on team.base_radius_m")

    @model_validator(mode="after")
    def _ranges(self) -> FaultDistribution:
        for name in ("onset_s", "duration_s", "level", "payload_scale"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ValueError(f"faults.{name}: [low, high] with low <= high (got {lo}, {hi})")
        if self.onset_s[0] < 0 or self.duration_s[0] <= 0 or self.payload_scale[0] <= 0:
            raise ValueError("faults.onset_s: onsets >= 0, durations and payload scales > 0")
        if self.level[0] < 0:
            raise ValueError(
                f"faults.level: fractions of the joint's peak demand, >= 0 (got {list(self.level)})"
            )
        if "torque_saturation" in self.kinds and self.level[1] > 1:
            raise ValueError(
                f"faults.level: at most 1 with torque_saturation among the kinds (got "
                f"{list(self.level)}; a limit above the joint's undisturbed peak demand never "
                "binds)"
            )
        return self


class Campaign(Strict):
    """A campaign file (module docstring)."""

    name: str
    description: str = ""
    scenario: str = "paper-nominal"
    overrides: list[str] = []
    controllers: dict[str, list[str]] = Field(min_length=1)
    faults: FaultDistribution = FaultDistribution()
    success_rms_m: float = Field(0.001, gt=0)
    seed: int = Field(0, ge=0, lt=2**63, description="the draws' seed (a 64-bit integer)")


def check(c: Campaign) -> dict[str, Any]:
    """Every controller's scenario loads, and the fault ranges fit it (onsets before the end of
    the run, so that the scored window from the onset to the end is not empty): a ConfigError
    naming the campaign's field, before any simulation. Returns each controller's resolved base
    scenario (as the row keys hash it)."""
    resolved = {}
    for name in c.controllers:
        try:
            sc = load_scenario(c.scenario, _base(c, name))
        except ConfigError as exc:
            raise ConfigError(
                f"controllers.{name}", exc.value, f"{exc.field}: {exc.allowed}"
            ) from None
        if c.faults.onset_s[1] >= sc.duration_s:
            raise ConfigError(
                "faults.onset_s",
                list(c.faults.onset_s),
                f"onsets before the end of the run (duration_s = {sc.duration_s} s)",
            )
        resolved[name] = sc.model_dump(mode="json")
        _check_draws(c, name)
    return resolved


#: which campaign field a refused draw's scenario field comes from
_DRAW_FIELDS = (("t_start_s", "faults.onset_s"), ("t_end_s", "faults.duration_s"),
                ("limit_nm", "faults.level"), ("bias_nm", "faults.level"),
                ("mass_scale", "faults.payload_scale"), ("inertia_scale", "faults.payload_scale"),
                ("base_radius_m", "faults.base_jitter_m"))  # fmt: skip


def _corner_draws(c: Campaign) -> list[dict[str, Any]]:
    """Draws at the corners of the fault ranges (each range at its low end, then one at a time
    at its high end), for every fault kind: what a constraint on one draw is checked on before
    any simulation (the constraints are bounds, met at the ends of the ranges if anywhere)."""
    f = c.faults
    low = {"onset_s": f.onset_s[0], "duration_s": f.duration_s[0], "level": f.level[0],
           "payload_scale": f.payload_scale[0], "base_jitter_m": -f.base_jitter_m}  # fmt: skip
    high = {"onset_s": f.onset_s[1], "duration_s": f.duration_s[1], "level": f.level[1],
            "payload_scale": f.payload_scale[1], "base_jitter_m": f.base_jitter_m}  # fmt: skip
    out = []
    for kind in f.kinds:
        for vary in (None, *high):
            d = dict(low, **({vary: high[vary]} if vary else {}))
            out.append({"draw": 0, "kind": kind, "arm": 0, "joint": 0, "sign": 1.0, **d})
    return out


def _check_draws(c: Campaign, controller: str) -> None:
    """ConfigError naming the campaign's field when a draw at a corner of the fault ranges
    makes a scenario that is refused (a fault inside the allocation's calibration, a limit the
    scenario does not allow...): before any simulation, not after the first runs. The peak
    demand is taken as 1 N m on every joint here (the levels' zero and sign are kept)."""
    peak = [1.0] * sum(_joints(c))
    for d in _corner_draws(c):
        try:
            load_scenario(c.scenario, run_spec(c, d, controller, peak))
        except ConfigError as exc:
            field = next((f for key, f in _DRAW_FIELDS if str(exc.field).endswith(key)), None)
            if field is None:  # (not a drawn field: the controller's own overrides)
                field, value = f"controllers.{controller}", c.controllers[controller]
            else:
                value = getattr(c.faults, field.removeprefix("faults."))
            raise ConfigError(
                field,
                list(value) if isinstance(value, tuple) else value,
                f"a {d['kind']} draw of controller {controller!r} at onset {d['onset_s']:g} s "
                f"is refused by its scenario ({exc.field}: {exc.allowed})",
            ) from None


def builtin_campaigns() -> list[str]:
    return builtin_names("campaigns")


def load_campaign(name_or_path: str) -> Campaign:
    return load_model_file("campaign", name_or_path, "campaigns", Campaign)


def draw(c: Campaign, i: int, n_arms: int, n_joints: list[int]) -> dict[str, Any]:
    """Draw i of the campaign (deterministic in (seed, i))."""
    rng = np.random.default_rng([c.seed, i])
    f = c.faults
    kind = f.kinds[int(rng.integers(len(f.kinds)))]
    arm = int(rng.integers(n_arms))
    joint = int(rng.integers(n_joints[arm]))
    onset = float(rng.uniform(*f.onset_s))
    duration = float(rng.uniform(*f.duration_s))
    level = float(rng.uniform(*f.level))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    payload = float(rng.uniform(*f.payload_scale))
    jitter = float(rng.uniform(-f.base_jitter_m, f.base_jitter_m)) if f.base_jitter_m else 0.0
    return {"draw": i, "kind": kind, "arm": arm, "joint": joint, "onset_s": onset,
            "duration_s": duration, "level": level, "sign": sign, "payload_scale": payload,
            "base_jitter_m": jitter}  # fmt: skip


def _base(c: Campaign, controller: str) -> list[str]:
    return [*c.overrides, "disturbances=[]", *c.controllers[controller]]


def demand(c: Campaign, controller: str) -> list[float]:
    """The undisturbed peak |tau_cmd| of every joint under this controller (one nominal run of
    the base scenario; cached in the campaign's folder by the caller)."""
    from .job import run_scenario

    sc = load_scenario(c.scenario, _base(c, controller))
    log, m = run_scenario(sc, None, figure=False)
    if m["diverged"]:
        raise ConfigError("controllers", controller, "a controller that runs undisturbed")
    return [float(v) for v in np.abs(log["tau_cmd"]).max(axis=0)]


def run_spec(c: Campaign, d: dict[str, Any], controller: str, peak: list[float]) -> list[str]:
    """The scenario overrides of one run (draw d under a controller)."""
    sc0 = load_scenario(c.scenario, _base(c, controller))
    T = sc0.duration_s
    t0 = min(d["onset_s"], T - sc0.control_period_s * 2)
    t1 = min(t0 + d["duration_s"], T)
    k = sum(_joints(c)[: d["arm"]]) + d["joint"]
    dist: dict[str, Any] = {"arm": d["arm"], "joint": d["joint"], "t_start_s": t0, "t_end_s": t1}
    if d["kind"] == "torque_saturation":
        dist.update(kind="torque_saturation", limit_nm=d["level"] * peak[k])
    elif d["kind"] == "joint_failure":
        dist.update(kind="joint_failure", mode="free")
    else:
        dist.update(kind="torque_bias", bias_nm=d["sign"] * d["level"] * peak[k])
    dists = [dist]
    if d["payload_scale"] != 1.0:
        dists.append({"kind": "payload_mismatch", "mass_scale": d["payload_scale"],
                      "inertia_scale": d["payload_scale"]})  # fmt: skip
    over = [*_base(c, controller), f"disturbances={json.dumps(dists)}",
            f"windows={{score: {{t0: {t0}, t1: {T}}}}}"]  # fmt: skip
    if d["base_jitter_m"]:
        over.append(f"team.base_radius_m={sc0.team.base_radius_m + d['base_jitter_m']}")
    if sc0.plant.kind == "mujoco":  # each draw its own arms (only off exact arms: realism):
        # draw i on the arms of seed (the base's plant.model_error_seed, 0 unless given) + i
        over.append(f"plant.model_error_seed={sc0.plant.model_error_seed + d['draw']}")
    return over


def _joints(c: Campaign) -> list[int]:
    from ..scenario.schema import joint_count_of_entry

    sc = load_scenario(c.scenario, c.overrides)
    return [joint_count_of_entry(a) for a in sc.team.arms]


def run_one(c: Campaign, i: int, controller: str, peak: list[float]) -> dict[str, Any]:
    """One row: draw i under the controller, simulated and scored (module docstring)."""
    from .job import run_scenario
    from .resume import run_key

    joints = _joints(c)
    d = draw(c, i, len(joints), joints)
    sc = load_scenario(c.scenario, run_spec(c, d, controller, peak))
    _, m = run_scenario(sc, None, figure=False)
    w = m["windows"].get("score", {}) if not m["diverged"] else {}
    rms = w.get("rms_pos_error_m")
    return {
        "campaign": c.name,
        "seed": c.seed,
        **d,
        "controller": controller,
        "diverged": bool(m["diverged"]),
        "rms_pos_m": rms,
        "rms_att_rad": w.get("rms_att_error_rad"),
        "peak_pos_m": w.get("peak_pos_error_m"),
        "success": succeeded(bool(m["diverged"]), rms, c.success_rms_m),
        # the fault detection (the allocation's sensed and observed modes; theory §13)
        **_diagnosis(m, sum(joints[: d["arm"]]) + d["joint"]),
        "wall_time_s": m["wall_time_s"],
        "run_key": run_key(sc),
        # the libraries it ran on, where it ran (a Dask worker's install, not the client's)
        "versions": versions_hash(),
    }


def _diagnosis(m: dict[str, Any], joint_index: int) -> dict[str, Any]:
    """The row's detection columns (coopmanip.analysis.metrics.fault_diagnosis): detected,
    isolated_joint (team index, -1: none), detection_delay_s (from the onset),
    first_effect_s (the first step the joint does not deliver what it is sent),
    detection_delay_effect_s (from that step) and estimate_error_nm (None: none),
    false_alarm, and isolated_correctly (the isolated joint is the faulty one)."""
    diag = m.get("fault_diagnosis") or {}
    iso = diag.get("isolated_joint")
    return {
        "fault_joint_index": joint_index,
        "detected": bool(diag.get("detected") or False),
        "isolated_joint": -1 if iso is None else int(iso),
        "isolated_correctly": iso is not None and int(iso) == joint_index,
        "detection_delay_s": diag.get("detection_delay_s"),
        "first_effect_s": diag.get("first_effect_s"),
        "detection_delay_effect_s": diag.get("detection_delay_effect_s"),
        "estimate_error_nm": diag.get("estimate_error_nm"),
        "false_alarm": bool(diag.get("false_alarm") or False),
    }


def succeeded(diverged: bool, rms_pos_m: float | None, bound_m: float) -> bool:
    """The campaign's success rule: the run did not diverge and its RMS load position error
    over the scored window (onset to end) is strictly below the bound (a missing or non-finite
    error is a failure)."""
    return (
        (not diverged)
        and rms_pos_m is not None
        and bool(np.isfinite(rms_pos_m))
        and (rms_pos_m < bound_m)
    )


def _row_key(c: Campaign, i: int, controller: str, scenario: dict[str, Any]) -> str:
    """What one row depends on: the resolved scenario of the controller (``scenario``: its
    content after the campaign's and the controller's overrides, not the scenario's name or
    path, so that an edited scenario file redoes its rows), the fault distributions, the seed
    and success bound, the draw index and the code (so adding draws or controllers keeps the
    others' rows; changing any of these redoes them)."""
    import hashlib

    faults = c.faults.model_dump(mode="json")
    parts = [scenario, faults, c.seed, c.success_rms_m, i, controller, code_version()]
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:20]


def _task(args: tuple[Campaign, int, str, list[float], str, str]) -> dict[str, Any]:
    c, i, ctrl, peak, out, key = args
    row = {**run_one(c, i, ctrl, peak), "row_key": key}
    write_json_atomic(Path(out) / "runs" / f"{key}.json", row)
    return row


def _saved_row(path: Path, key: str) -> dict[str, Any] | None:
    """The saved row of a run file, or None (and the file removed) when it is not one: not
    JSON (a torn or edited file), or a row of another key."""
    if not path.is_file():
        return None
    try:
        row = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        row = None
    if not isinstance(row, dict) or row.get("row_key") != key:
        path.unlink(missing_ok=True)
        return None
    return row


def campaign(
    c: Campaign,
    out_dir: str | Path,
    runs: int,
    jobs: int = 2,
    dask_address: str | None = None,
    on_done: Callable[[dict[str, Any], int, int], None] | None = None,
) -> dict[str, Path]:
    """Run draws 0..runs-1 under every controller (what is not saved yet), then tabulate and
    summarize. ``dask_address``: run on that Dask cluster instead of local processes."""
    if runs < 1:
        raise ConfigError("--runs", runs, "at least 1")
    resolved = check(c)
    client = _dask_client(dask_address) if dask_address else None
    try:
        return _campaign(c, Path(out_dir), runs, jobs, client, on_done, resolved)
    finally:
        if client is not None:
            client.close()


def _dask_client(address: str) -> Any:
    """A client of the Dask scheduler at address (tcp://HOST:PORT or HOST:PORT); a malformed
    address, or one where no scheduler answers within DASK_CONNECT_S, is a ConfigError (exit 2,
    before any run)."""
    import re

    m = re.fullmatch(
        r"(?:(?:tcp|tls)://)?(?:[A-Za-z0-9_.\-]+|\[[0-9a-fA-F:]+\]):(\d{1,5})", address
    )
    if m is None or not 0 < int(m.group(1)) < 65536:
        raise ConfigError("--dask", address, "a scheduler address, tcp://HOST:PORT")
    from distributed import Client

    try:
        return Client(address, timeout=DASK_CONNECT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(
            "--dask", address, f"a running Dask scheduler (none answered in {DASK_CONNECT_S} s: "
            f"{type(exc).__name__})"
        ) from None  # fmt: skip


#: how long to wait for a Dask scheduler to answer [s]
DASK_CONNECT_S = 10


def _campaign(
    c: Campaign,
    out: Path,
    runs: int,
    jobs: int,
    client: Any,
    on_done: Callable[[dict[str, Any], int, int], None] | None,
    resolved: dict[str, Any],
) -> dict[str, Path]:
    (out / "runs").mkdir(parents=True, exist_ok=True)
    clean_partials(out)
    peaks_file = out / "demand.json"
    try:
        peaks = json.loads(peaks_file.read_text()) if peaks_file.is_file() else {"peak": {}}
        if not isinstance(peaks.get("peak"), dict):
            raise ValueError
    except (ValueError, AttributeError):  # torn or edited: measured again
        peaks = {"peak": {}}
    for name in c.controllers:  # each controller's undisturbed demand, once, keyed
        key = _row_key(c, -1, name, resolved[name])
        if peaks.get("key", {}).get(name) != key:
            peaks["peak"][name] = demand(c, name)
            peaks.setdefault("key", {})[name] = key
            write_json_atomic(peaks_file, peaks)
    wanted = [(i, ctrl, _row_key(c, i, ctrl, resolved[ctrl])) for i in range(runs)
              for ctrl in c.controllers]  # fmt: skip
    rows: dict[str, dict[str, Any]] = {}
    for _, _, key in wanted:
        row = _saved_row(out / "runs" / f"{key}.json", key)
        if row is not None:
            rows[key] = row
    todo = [(i, ctrl, key) for i, ctrl, key in wanted if key not in rows]
    tasks = [(c, i, ctrl, peaks["peak"][ctrl], str(out), key) for i, ctrl, key in todo]
    done = len(wanted) - len(todo)

    def finished(row: dict[str, Any]) -> None:
        nonlocal done
        rows[row["row_key"]] = row
        done += 1
        if on_done:
            on_done(row, done, len(wanted))

    if tasks:
        if client is not None:
            from distributed import as_completed as dask_completed

            futs = client.map(_task, tasks, pure=False)
            for fut in dask_completed(futs):
                finished(fut.result())
        elif jobs <= 1:
            for t in tasks:
                finished(_task(t))
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                for fut in as_completed([pool.submit(_task, t) for t in tasks]):
                    finished(fut.result())
    return summarize(c, [rows[key] for _, _, key in wanted], out)


def table(rows: list[dict[str, Any]], path: Path) -> Path:
    """results.parquet: one row per run, in draw then controller order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = list(rows[0])
    data = {k: [r.get(k) for r in rows] for k in cols}
    tmp = path.with_suffix(".parquet.part")
    pq.write_table(pa.table(data), tmp, write_page_checksum=True)  # (read_parquet checks it)
    tmp.replace(path)
    return path


def bootstrap_ci(success: np.ndarray, reps: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95 % percentile bootstrap interval of a success rate: the 2.5 and 97.5 percentiles of
    the rates of ``reps`` resamples with replacement (seeded: reproducible)."""
    if len(success) == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = rng.choice(success, size=(reps, len(success)), replace=True).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


#: what every reader of a campaign's results.parquet takes from each row
RESULT_COLUMNS = {"controller": str, "kind": str, "success": bool, "rms_pos_m": NUM_OR_NONE}


def read_results(path: str | Path, columns: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """A campaign's results.parquet through its guard (coopmanip.saved): readable, at least one
    row, and RESULT_COLUMNS (plus ``columns``) of their types in every row."""
    return read_parquet(path, {**RESULT_COLUMNS, **(columns or {})}, "a campaign's results")


def statistics(rows: list[dict[str, Any]], controllers: list[str], kinds: list[str]) -> list[dict]:
    """summary.md's table: per controller and fault kind ("all", then each kind with rows),
    the run count, the success rate and its bootstrap interval, and the median and p90 of the
    RMS load position error. A diverged run (no error) counts as an infinite error, so the
    quantiles are the nearest-rank ones of the sorted errors (an interpolated quantile would
    be infinite or undefined beside one)."""
    out = []
    for ctrl in controllers:
        for kind in ("all", *kinds):
            sel = [r for r in rows if r["controller"] == ctrl and kind in ("all", r["kind"])]
            if not sel:
                continue
            s = np.array([r["success"] for r in sel], float)
            lo, hi = bootstrap_ci(s)
            err = np.array([r["rms_pos_m"] if r["rms_pos_m"] is not None else np.inf for r in sel])
            med, p90 = (float(np.percentile(err, q, method="nearest")) for q in (50, 90))
            out.append({"controller": ctrl, "kind": kind, "runs": len(sel),
                        "success_rate": float(s.mean()), "ci_low": lo, "ci_high": hi,
                        "median_rms_pos_m": med, "p90_rms_pos_m": p90})  # fmt: skip
    return out


def detection_statistics(
    rows: list[dict[str, Any]], controllers: list[str], kinds: list[str]
) -> list[dict]:
    """summary.md's second table: per controller that detected or alarmed at all, and per
    fault kind, the share of faults detected, of detected faults isolated to the faulty joint,
    the median and p90 detection delay (from the onset, and from the fault's first effect:
    a saturation acts only once its demand reaches the limit; rows saved before that column
    give NaN), the median estimate error (the observed mode's) and the share of runs with a
    false alarm."""
    out = []
    for ctrl in controllers:
        mine = [r for r in rows if r["controller"] == ctrl]
        if not any(r.get("detected") or r.get("false_alarm") for r in mine):
            continue
        for kind in ("all", *kinds):
            sel = [r for r in mine if kind in ("all", r["kind"])]
            if not sel:
                continue
            det = [r for r in sel if r.get("detected")]
            delay = np.array([r.get("detection_delay_s") for r in det], float)
            effect = np.array([r.get("detection_delay_effect_s") for r in det], float)
            effect = effect[np.isfinite(effect)]
            err = np.array([r.get("estimate_error_nm") for r in det], float)
            err = err[np.isfinite(err)]
            out.append({
                "controller": ctrl, "kind": kind, "runs": len(sel),
                "detected": len(det) / len(sel),
                "isolated_correctly": (sum(bool(r.get("isolated_correctly")) for r in det)
                                       / len(det)) if det else float("nan"),
                "median_delay_s": _quantile(delay, 50), "p90_delay_s": _quantile(delay, 90),
                "median_delay_effect_s": _quantile(effect, 50),
                "p90_delay_effect_s": _quantile(effect, 90),
                "median_estimate_error_nm": _quantile(err, 50),
                "false_alarm": sum(bool(r.get("false_alarm")) for r in sel) / len(sel),
            })  # fmt: skip
    return out


def _quantile(a: np.ndarray, p: float) -> float:
    """The nearest-rank percentile p of a (NaN when a is empty)."""
    return float(np.percentile(a, p, method="nearest")) if len(a) else float("nan")


def _fmt_ms(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v * 1e3:.3g}"


def _fmt_share(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.0%}"


def _fmt_mm(v: float) -> str:
    return "div" if not np.isfinite(v) else f"{v * 1e3:.3g}"


def _provenance(rows: list[dict[str, Any]]) -> str:
    """The summary's line on the libraries the rows ran on (coopmanip.provenance): this
    install's when every row says so, else how many rows ran on which (a cluster of mixed
    installs, or rows saved before the rows recorded it)."""
    mine = versions_hash()
    counts: dict[str, int] = {}
    for r in rows:
        key = r.get("versions") or "unrecorded"
        counts[key] = counts.get(key, 0) + 1
    if set(counts) == {mine}:
        return f"Every row ran on {describe()} (versions {mine})."
    parts = ", ".join(f"{n} on {k}" for k, n in sorted(counts.items()))
    return (
        f"The rows ran on more than one install of the libraries ({parts}; this one, {mine}: "
        f"{describe()}): rows from different installs may differ (coopmanip.provenance)."
    )


def summarize(c: Campaign, rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    paths = {"results.parquet": table(rows, out / "results.parquet")}
    lines = [
        f"# Campaign {c.name}",
        "",
        f"{len(rows)} runs: {len(rows) // len(c.controllers)} random single-joint faults x "
        f"{len(c.controllers)} controllers on `{c.scenario}` (seed {c.seed}). Success: not "
        f"diverged and RMS load position error from the onset to the end below "
        f"{c.success_rms_m * 1e3:g} mm. 95 % bootstrap intervals.",
        "",
        "| controller | fault | runs | success | 95 % CI | median RMS [mm] | p90 RMS [mm] |",
        "|---|---|---|---|---|---|---|",
    ]
    for st in statistics(rows, list(c.controllers), list(c.faults.kinds)):
        lines.append(
            f"| {st['controller']} | {st['kind']} | {st['runs']} | {st['success_rate']:.0%} | "
            f"{st['ci_low']:.0%}-{st['ci_high']:.0%} | {_fmt_mm(st['median_rms_pos_m'])} | "
            f"{_fmt_mm(st['p90_rms_pos_m'])} |"
        )
    lines += ["", _provenance(rows)]
    det = detection_statistics(rows, list(c.controllers), list(c.faults.kinds))
    if det:
        lines += [
            "",
            "Fault detection (the allocation's sensed and observed modes): the share of faults "
            "detected during their window, of those the share isolated to the faulty joint, "
            "the delay from the onset and from the fault's first effect (the first step the "
            "joint does not deliver what it is sent: a saturation acts once its demand reaches "
            "the limit), the observed mode's estimate error of the missing torque, and the share "
            "of runs with a detection outside the fault's window (false alarm).",
            "",
            "| controller | fault | runs | detected | isolated correctly | median delay [ms] | "
            "p90 delay [ms] | from the effect, median / p90 [ms] | median estimate error [N m] "
            "| false alarms |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for st in det:
            e = st["median_estimate_error_nm"]
            lines.append(
                f"| {st['controller']} | {st['kind']} | {st['runs']} | "
                f"{_fmt_share(st['detected'])} | {_fmt_share(st['isolated_correctly'])} | "
                f"{_fmt_ms(st['median_delay_s'])} | {_fmt_ms(st['p90_delay_s'])} | "
                f"{_fmt_ms(st['median_delay_effect_s'])} / {_fmt_ms(st['p90_delay_effect_s'])} | "
                f"{'-' if not np.isfinite(e) else f'{e:.3g}'} | {_fmt_share(st['false_alarm'])} |"
            )
    paths["summary.md"] = write_text_atomic(out / "summary.md", "\n".join(lines) + "\n")
    from ..analysis.figures import campaign_figures

    paths.update(campaign_figures(rows, list(c.controllers), c.success_rms_m, out))
    return paths
