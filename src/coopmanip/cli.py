"""The ``coopmanip`` command line (typer): run, reproduce, plot, scenarios, demo."""

from __future__ import annotations

import atexit
import gc
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

try:  # typer vendors click; its exceptions are typer's own
    from typer._click.exceptions import ClickException
except ImportError:  # pragma: no cover - a typer that depends on click instead
    from click import ClickException  # type: ignore[assignment]

from .errors import (
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_INCOMPLETE,
    ConfigError,
    CoopmanipError,
    IncompleteError,
)
from .io import ensure_output_dir, ensure_output_file

os.environ.setdefault("MUJOCO_GL", "egl")

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Adaptive cooperative manipulation: simulate, reproduce, compare.",
)


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"coopmanip {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version and exit"
    ),
) -> None:
    """Adaptive cooperative manipulation: simulate, reproduce, compare."""


def _progress_bar(total_s: float):  # type: ignore[no-untyped-def]
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    prog = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
        TimeRemainingColumn(),
    )
    return prog


_DURATION = typer.Option(
    None, "--duration", help="run for T s: the disturbances and result windows past T clipped "
    "(each change noted), unlike --set duration_s=T, which refuses them",
)  # fmt: skip


@app.command()
def run(
    scenario: str = typer.Argument(
        ..., help="built-in name (see `coopmanip scenarios`) or a YAML path"
    ),
    out: str = typer.Option("out/run", "--out", help="output folder"),
    case: str | None = typer.Option(None, help="a or b (overrides the scenario)"),
    adaptive: bool | None = typer.Option(None, "--adaptive/--no-adaptive"),
    plant: str | None = typer.Option(None, help="mujoco, ideal or rigid_chain"),
    set_: list[str] = typer.Option([], "--set", help="override a field: key.sub=value"),
    gains: str | None = typer.Option(None, "--gains", help="a best_gains.yaml of coopmanip tune"),
    duration: float | None = _DURATION,
) -> None:
    """One simulation: log.npz, metrics.json, scenario.yaml and run.png in OUT."""
    from .experiments.job import run_scenario

    sc = _load(
        scenario, _scenario_overrides(set_, case, adaptive, plant, gains, scenario), duration
    )
    out_dir = ensure_output_dir(out)
    _teams_reachable([sc])  # an unreachable grasp is bad input, before the progress bar
    prog = _progress_bar(sc.duration_s)
    with prog:
        task = prog.add_task(
            f"{sc.name} {getattr(sc.controller, 'case', sc.controller.kind)}",
            total=sc.duration_s,
        )
        last = [0.0]

        def tick(t: float) -> None:
            if t - last[0] >= 0.05:
                prog.update(task, completed=t)
                last[0] = t

        _, metrics = run_scenario(sc, out_dir, progress=tick)
        prog.update(task, completed=sc.duration_s)
    if metrics["diverged"]:
        typer.secho(
            f"diverged at t = {metrics['diverged_at_s']:.3f} s: "
            f"{metrics['diverged_where']} (not scored)",
            fg=typer.colors.YELLOW,
        )
    else:
        w = metrics["windows"]
        for name, m in w.items():
            typer.echo(
                f"{name:>8}: RMS pos {m['rms_pos_error_m'] * 1e3:.3f} mm, "
                f"RMS att {m['rms_att_error_rad'] * 1e3:.3f} mrad"
            )
    typer.echo(_margin_line(sc))
    typer.echo(
        f"log: {out_dir / 'log.npz'}\nmetrics: {out_dir / 'metrics.json'}\n"
        f"figure: {out_dir / 'run.png'}"
    )
    if metrics["diverged"]:
        raise typer.Exit(EXIT_DIVERGED)


def _load(scenario: str, overrides: list[str], duration: float | None) -> Any:
    """The scenario with its overrides, clipped to ``duration`` when given (notes printed)."""
    from .scenario.schema import load_scenario, load_scenario_clipped

    if duration is None:
        return load_scenario(scenario, overrides)
    if any(o.split("=", 1)[0].strip() == "duration_s" for o in overrides):
        raise ConfigError("--duration", duration, "either --duration or --set duration_s, not both")
    sc, notes = load_scenario_clipped(scenario, overrides, duration)
    for line in notes:
        typer.secho(f"note: {line}", fg=typer.colors.YELLOW, err=True)
    return sc


def _scenario_overrides(
    set_: list[str],
    case: str | None,
    adaptive: bool | None,
    plant: str | None,
    gains: str | None,
    scenario: str,
) -> list[str]:
    """The --set overrides with run's shorthand options folded in (run and agents share them)."""
    overrides = list(set_)
    if gains is not None:
        from .experiments.tune import gains_overrides

        overrides = gains_overrides(gains, scenario, overrides)
    if case is not None:
        overrides.append(f"controller.case={case}")
    if adaptive is not None:
        overrides.append(f"controller.adaptive={str(adaptive).lower()}")
    if plant is not None:
        overrides.append(f"plant.kind={plant}")
    return overrides


def _agent_settings(kill: list[str], stop: list[str], **opts: Any) -> Any:
    """The runtime's settings from the commands' options (their names are the fields')."""
    from .agents.setup import AgentSettings, parse_arm_at

    rate = opts.pop("torque_rate_limit")
    return AgentSettings(
        torque_rate_limit_nm_per_s=rate,
        kill_agent=tuple(parse_arm_at(x, "--kill-agent") for x in kill),
        stop_agent=tuple(parse_arm_at(x, "--stop-agent") for x in stop),
        **opts,
    )


_TIMING = typer.Option("lockstep", "--timing", help="lockstep: a barrier per period")
_WATCHDOG = typer.Option(0.02, "--watchdog-s", help="a driver's hold before its reaction [s]")
_REACTION = typer.Option("brake", "--reaction", help="a lost agent's arm: brake or float")
_RATE = typer.Option(
    1000.0, "--torque-rate-limit", help="an agent's torque-rate limit [N m/s] (inf: none)"
)
_LOCKSTEP_TIMEOUT = typer.Option(
    60.0, "--lockstep-timeout-s", help="lockstep: wall time before a silent agent is lost [s]"
)
_START_TIMEOUT = typer.Option(
    300.0, "--start-timeout-s", help="wall time for every process to connect [s]"
)
_DELAY = typer.Option(0, "--delay-periods", help="the exchanged data is this many periods old")
_LOSS = typer.Option(0.0, "--loss", help="probability that a message is lost (seeded)")
_LOSS_SEED = typer.Option(0, "--loss-seed", help="the seed of the losses")
_LOAD_SOURCE = typer.Option(
    "tracker", "--load-source", help="tracker (the plant's) or kinematics (each agent's arm)"
)
_EXCHANGE = typer.Option(
    "auto", "--exchange", help="auto (the smallest the law allows) or arm_state (replicated)"
)


@app.command()
def agents(
    scenario: str = typer.Argument(..., help="built-in name or a YAML path"),
    out: str = typer.Option("out/agents", "--out", help="output folder"),
    case: str | None = typer.Option(None, help="a or b (overrides the scenario)"),
    adaptive: bool | None = typer.Option(None, "--adaptive/--no-adaptive"),
    plant: str | None = typer.Option(None, help="the plant server drives mujoco"),
    set_: list[str] = typer.Option([], "--set", help="override a field: key.sub=value"),
    gains: str | None = typer.Option(None, "--gains", help="a best_gains.yaml of coopmanip tune"),
    timing: str = _TIMING,
    watchdog_s: float = _WATCHDOG,
    reaction: str = _REACTION,
    torque_rate_limit: float = _RATE,
    lockstep_timeout_s: float = _LOCKSTEP_TIMEOUT,
    start_timeout_s: float = _START_TIMEOUT,
    delay_periods: int = _DELAY,
    loss: float = _LOSS,
    loss_seed: int = _LOSS_SEED,
    exchange: str = _EXCHANGE,
    load_source: str = _LOAD_SOURCE,
    kill_agent: list[str] = typer.Option([], "--kill-agent", help="ARM@T: SIGKILL at T [s]"),
    stop_agent: list[str] = typer.Option([], "--stop-agent", help="ARM@T: SIGSTOP at T [s]"),
    duration: float | None = _DURATION,
) -> None:
    """The team as agents: the plant server and one process per arm on this machine, over
    zenoh on loopback; writes what run writes plus the network's figures (metrics.json's
    "agents")."""
    from .agents.launch import run_agents
    from .errors import EXIT_TEAM_STOPPED

    sc = _load(
        scenario, _scenario_overrides(set_, case, adaptive, plant, gains, scenario), duration
    )
    settings = _agent_settings(
        kill_agent, stop_agent, timing=timing, watchdog_s=watchdog_s, reaction=reaction,
        torque_rate_limit=torque_rate_limit, lockstep_timeout_s=lockstep_timeout_s,
        start_timeout_s=start_timeout_s, delay_periods=delay_periods, loss=loss,
        loss_seed=loss_seed, exchange=exchange, load_source=load_source,
    )  # fmt: skip
    settings.check(len(sc.team.arms), sc.duration_s)
    if sc.plant.kind != "mujoco":
        raise ConfigError("plant.kind", sc.plant.kind, "mujoco: the plant server drives it")
    out_dir = ensure_output_dir(out)
    _teams_reachable([sc])
    typer.echo(f"{sc.name}: plant server and {len(sc.team.arms)} agents ({settings.timing})")
    _, metrics = run_agents(sc, settings, out_dir, echo=typer.echo)
    a = metrics["agents"]
    net = a["network"]
    if metrics.get("team_stopped"):
        ts = metrics["team_stopped"]
        typer.secho(
            f"team stopped at t = {ts['at_s']:.3f} s: agent {ts['arm']} lost "
            f"({a['lost'][0]['why']}); held by the drivers, not scored",
            fg=typer.colors.YELLOW,
        )
    elif metrics["diverged"]:
        typer.secho(
            f"diverged at t = {metrics['diverged_at_s']:.3f} s: {metrics['diverged_where']} "
            "(not scored)",
            fg=typer.colors.YELLOW,
        )
    else:
        for name, m in metrics["windows"].items():
            typer.echo(f"{name:>8}: {_rms_line(m)}")
    per = [f"{x.get('sent_bytes_per_period', 0):.0f}" for x in a["agents"]]
    typer.echo(
        f"network: command latency p50 {net['command_latency_p50_us'] or 0:.0f} us, "
        f"p99 {net['command_latency_p99_us'] or 0:.0f} us; missed periods "
        f"{net['missed_periods'] or 0}; bytes sent per period per agent {', '.join(per)}; "
        f"replica spread {a['replica_spread_max']:.3g}"
    )
    typer.echo(f"log: {out_dir / 'log.npz'}\nmetrics: {out_dir / 'metrics.json'}")
    if metrics.get("team_stopped"):
        raise typer.Exit(EXIT_TEAM_STOPPED)
    if metrics["diverged"]:
        raise typer.Exit(EXIT_DIVERGED)


def _rms_line(m: dict[str, Any]) -> str:
    pos, att = m.get("rms_pos_error_m"), m.get("rms_att_error_rad")
    if pos is None or att is None:
        return "RMS not defined (no period in the window)"
    return f"RMS pos {pos * 1e3:.3f} mm, RMS att {att * 1e3:.3f} mrad"


@app.command("plant-server")
def plant_server(
    scenario: str = typer.Argument(..., help="built-in name or a YAML path"),
    listen: str = typer.Option(..., "--listen", help="endpoint tcp/HOST:PORT to listen on"),
    out: str = typer.Option("out/plant-server", "--out", help="folder for its log"),
    set_: list[str] = typer.Option([], "--set", help="override a field: key.sub=value"),
    timing: str = _TIMING,
    watchdog_s: float = _WATCHDOG,
    reaction: str = _REACTION,
    torque_rate_limit: float = _RATE,
    lockstep_timeout_s: float = _LOCKSTEP_TIMEOUT,
    start_timeout_s: float = _START_TIMEOUT,
    delay_periods: int = _DELAY,
    loss: float = _LOSS,
    loss_seed: int = _LOSS_SEED,
    exchange: str = _EXCHANGE,
    load_source: str = _LOAD_SOURCE,
    kill_agent: list[str] = typer.Option([], "--kill-agent", help="ARM@T: SIGKILL at T [s]"),
    stop_agent: list[str] = typer.Option([], "--stop-agent", help="ARM@T: SIGSTOP at T [s]"),
) -> None:
    """The MuJoCo plant as each arm's driver, for agents started with `coopmanip agent`."""
    from .agents.server import serve
    from .agents.transport import check_listen
    from .io import write_json_atomic
    from .scenario.schema import load_scenario

    sc = load_scenario(scenario, list(set_))
    settings = _agent_settings(
        kill_agent, stop_agent, timing=timing, watchdog_s=watchdog_s, reaction=reaction,
        torque_rate_limit=torque_rate_limit, lockstep_timeout_s=lockstep_timeout_s,
        start_timeout_s=start_timeout_s, delay_periods=delay_periods, loss=loss,
        loss_seed=loss_seed, exchange=exchange, load_source=load_source,
    )  # fmt: skip
    settings.check(len(sc.team.arms), sc.duration_s)
    check_listen(listen, "--listen")
    out_dir = ensure_output_dir(out)

    def ready(ep: str) -> None:
        (out_dir / "ready").write_text(ep)
        typer.echo(f"listening on {ep}")

    res = serve(sc, settings, listen, ready=ready, echo=typer.echo)
    from .runlog import RunLog

    RunLog(res.data, res.meta).save(out_dir / "plant.npz")
    write_json_atomic(out_dir / "plant-server.json", {"meta": res.meta, "net": res.net})
    typer.echo(f"plant log: {out_dir / 'plant.npz'}")


@app.command()
def agent(
    scenario: str = typer.Argument(..., help="built-in name or a YAML path"),
    arm: int = typer.Option(..., "--arm", help="the arm this agent drives (0-based)"),
    connect: str = typer.Option(..., "--connect", help="the plant server's endpoint"),
    log: str | None = typer.Option(None, "--log", help="write the agent's log here (.npz)"),
    set_: list[str] = typer.Option([], "--set", help="override a field: key.sub=value"),
    timing: str = _TIMING,
    watchdog_s: float = _WATCHDOG,
    reaction: str = _REACTION,
    torque_rate_limit: float = _RATE,
    lockstep_timeout_s: float = _LOCKSTEP_TIMEOUT,
    start_timeout_s: float = _START_TIMEOUT,
    delay_periods: int = _DELAY,
    loss: float = _LOSS,
    loss_seed: int = _LOSS_SEED,
    exchange: str = _EXCHANGE,
    load_source: str = _LOAD_SOURCE,
) -> None:
    """One arm's agent: connects to a plant server and drives arm ARM until the run ends."""
    from .agents.runtime import run_agent
    from .agents.transport import check_endpoint
    from .io import write_json_atomic
    from .scenario.schema import load_scenario

    sc = load_scenario(scenario, list(set_))
    settings = _agent_settings(
        [], [], timing=timing, watchdog_s=watchdog_s, reaction=reaction,
        torque_rate_limit=torque_rate_limit, lockstep_timeout_s=lockstep_timeout_s,
        start_timeout_s=start_timeout_s, delay_periods=delay_periods, loss=loss,
        loss_seed=loss_seed, exchange=exchange, load_source=load_source,
    )  # fmt: skip
    settings.check(len(sc.team.arms), sc.duration_s)
    if not 0 <= arm < len(sc.team.arms):
        raise ConfigError("--arm", arm, f"an arm 0..{len(sc.team.arms) - 1} of this team")
    check_endpoint(connect, "--connect")
    res = run_agent(sc, settings, arm, connect, log)
    if log is not None:
        write_json_atomic(Path(log).with_suffix(".json"), res.meta)
    typer.echo(f"agent {arm}: {res.meta['stop']} ({res.meta['periods_updated']} periods)")


@app.command()
def reproduce(
    out: str = typer.Option("out/reproduce", "--out", help="output folder"),
    jobs: int = typer.Option(max(1, min(2, os.cpu_count() or 1)), help="parallel runs"),
    force: bool = typer.Option(False, help="rerun finished runs too"),
    report_only: bool = typer.Option(False, help="only recompute claims, figures, report"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every run"),
    set_saturated: list[str] = typer.Option(
        [], "--set-saturated", help="override a field of the saturated runs only"
    ),
) -> None:
    """The paper's Section IV: Fig. 3's configurations, claims.json, fig3.png, REPORT.md."""
    from rich.progress import Progress

    from .experiments.reproduce import reproduce as _reproduce
    from .experiments.reproduce import run_matrix

    _jobs(jobs)
    total = len(run_matrix(tuple(set_), saturated_overrides=tuple(set_saturated)))
    out_dir = ensure_output_dir(out)
    with Progress(disable=report_only) as prog:
        task = prog.add_task("runs", total=total)

        def done(path: str, k: int, n: int) -> None:
            prog.update(
                task, completed=k, description=f"runs ({Path(path).parent.name}/{Path(path).name})"
            )

        paths = _reproduce(
            out_dir,
            jobs=jobs,
            overrides=tuple(set_),
            force=force,
            report_only=report_only,
            on_done=done,
            saturated_overrides=tuple(set_saturated),
        )
        prog.update(task, completed=total)
    claims = json.loads(Path(paths["claims"]).read_text())
    with_alloc = {c["id"]: c["holds"] for c in claims.get("claims_with_allocation", [])}
    typer.echo(f"  {'claim':<32} {'published law':<15} with sensed allocation")
    for c in claims["claims"]:
        mark = "holds" if c["holds"] else "DOES NOT HOLD"
        alloc = with_alloc.get(c["id"])
        other = "-" if alloc is None else ("holds" if alloc else "DOES NOT HOLD")
        typer.echo(f"  {c['id']:<32} {mark:<15} {other}")
    for name in ("fig3.png", "claims", "report"):
        if name in paths:
            label = {"fig3.png": "figure", "claims": "claims", "report": "report"}[name]
            typer.echo(f"{label}: {paths[name]}")


@app.command()
def plot(
    run_dir: Path = typer.Argument(..., help="a folder written by `run` or `reproduce`"),
) -> None:
    """Redraw the figures from saved logs, without simulating again."""
    from .analysis.figures import FIGURE_SERIES, run_figure
    from .analysis.metrics import ERROR_SERIES
    from .analysis.runfolder import read_run

    if (run_dir / "log.npz").is_file():
        run = read_run(run_dir, (*ERROR_SERIES, *FIGURE_SERIES), "plot")
        path = run_figure(run.log, run_dir / "run.png")
        typer.echo(f"figure: {path}")
        return
    if (run_dir / "paper").is_dir():
        from .experiments.reproduce import summarize

        paths = summarize(run_dir)
        typer.echo(f"figure: {paths.get('fig3.png')}\nreport: {paths['report']}")
        return
    raise CoopmanipError(f"{run_dir} holds neither a log.npz nor a reproduction")


@app.command()
def video(
    run_dir: Path = typer.Argument(..., help="a folder written by `run`"),
    out: str | None = typer.Option(
        None, "--out", help="a .gif or .mp4 file, by its suffix (default: RUN_DIR/run.gif)"
    ),
    fps: float = typer.Option(20.0, help="frames per second of the animation"),
    speed: float = typer.Option(1.0, help="simulated seconds per second of animation"),
    width: int = typer.Option(480, help="pixels"),
    height: int = typer.Option(360, help="pixels"),
) -> None:
    """Animate a saved run (replayed from its log, not simulated again): GIF or MP4."""
    from .analysis.video import render_run

    os.environ.setdefault("MUJOCO_GL", "egl")
    out_file = ensure_output_file(out) if out is not None else None
    path = render_run(run_dir, out_file, fps=fps, speed=speed, width=width, height=height)
    typer.echo(f"video: {path}")


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    from .scenario.schema import builtin_names, load_scenario

    for name in builtin_names():
        sc = load_scenario(name)
        typer.echo(f"{name:<16} {sc.description.strip()}")


@app.command()
def compare(
    out: str = typer.Option("out/compare", "--out", help="output folder"),
    teams: str = typer.Option("paper,trio,quad,mixed", help="comma-separated team names"),
    controllers: str = typer.Option("", help="comma-separated (default: all)"),
    disturbances: str = typer.Option("", help="comma-separated (default: all)"),
    seeds: int = typer.Option(
        1,
        help="runs per cell: seed s is plant.model_error_seed = s (one set of arms under "
        "--set plant.realism=lab; on exact arms nothing is random: a determinism check)",
    ),
    jobs: int = typer.Option(max(1, os.cpu_count() or 1), help="parallel runs"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every run"),
) -> None:
    """Controllers x disturbances x teams: results.csv (resumable), summary.md, summary.png."""
    from .experiments.compare import CONTROLLERS, DISTURBANCES, cell_scenario, grid
    from .experiments.compare import compare as _compare

    def split(text: str, default: list[str]) -> list[str]:
        return [x.strip() for x in text.split(",") if x.strip()] or default

    t = split(teams, ["paper"])
    c = split(controllers, list(CONTROLLERS))
    d = split(disturbances, list(DISTURBANCES))
    _jobs(jobs)
    cells = grid(t, c, d, seeds)
    # every cell validated (and its team's grasps solved) before the progress bar and the
    # first run
    _teams_reachable([cell_scenario(cell, tuple(set_)) for cell in cells])
    out_dir = ensure_output_dir(out)
    _with_progress(
        len(cells),
        lambda cell: f"{cell['team']}/{cell['controller']}/{cell['disturbance']}",
        lambda done: _compare(
            out_dir, t, c, d, seeds=seeds, jobs=jobs, on_done=done, overrides=tuple(set_),
            on_discard=_discarded,
        ),
    )  # fmt: skip


def _with_progress(
    total: int, label: Callable[[dict], str], work: Callable[[Callable], dict[str, Any]]
) -> None:
    """Run ``work(on_done)`` under one progress bar of ``total`` runs (each labelled by
    ``label(item)``), then print the paths it wrote."""
    from rich.progress import Progress

    with Progress() as prog:
        task = prog.add_task("runs", total=total)

        def done(item: dict, k: int, n: int) -> None:
            prog.update(task, completed=k, description=label(item))

        paths = work(done)
        prog.update(task, completed=total)
    for k, v in paths.items():
        typer.echo(f"{k}: {v}")


@app.command()
def sweep(
    scenario: str = typer.Argument(..., help="built-in name or YAML path"),
    vary: list[str] = typer.Option(
        [], "--vary", help="key=v1,v2,... (repeat for a grid), e.g. disturbances.0.limit_nm=4,6"
    ),
    out: str = typer.Option("out/sweep", "--out", help="output folder"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every run"),
    jobs: int = typer.Option(max(1, os.cpu_count() or 1), help="parallel runs"),
) -> None:
    """One scenario over a grid of field values: results.csv, a row per run (resumable)."""
    from rich.progress import Progress

    from .experiments.sweep import cells, parse_vary
    from .experiments.sweep import sweep as _sweep
    from .scenario.schema import load_scenario

    _jobs(jobs)
    grid = cells(parse_vary(vary))
    # every combination validated (and its team's grasps solved) before the progress bar
    _teams_reachable(
        [load_scenario(scenario, [*set_, *(f"{k}={v}" for k, v in cell.items())]) for cell in grid]
    )
    total = len(grid)
    out_dir = ensure_output_dir(out)
    with Progress() as prog:
        task = prog.add_task("runs", total=total)

        def done(cell: dict, k: int, n: int) -> None:
            prog.update(
                task, completed=k, description=" ".join(f"{a}={b}" for a, b in cell.items())
            )

        table = _sweep(
            scenario, out_dir, vary, overrides=tuple(set_), jobs=jobs, on_done=done,
            on_discard=_discarded,
        )  # fmt: skip
        prog.update(task, completed=total)
    typer.echo(f"table: {table}")
    for name in ("summary.md", "summary.png"):
        if (table.parent / name).is_file():
            typer.echo(f"{name}: {table.parent / name}")


@app.command()
def campaign(
    name: str | None = typer.Argument(
        None, help="a built-in campaign (`coopmanip campaign --list`) or a YAML path"
    ),
    runs: int | None = typer.Option(
        None, "--runs", help="fault draws, each under every controller"
    ),
    list_: bool = typer.Option(False, "--list", help="list the built-in campaigns and exit"),
    out: str = typer.Option("out/campaign", "--out", help="output folder"),
    jobs: int = typer.Option(max(1, os.cpu_count() or 1), help="local parallel runs"),
    dask: str | None = typer.Option(None, "--dask", help="address of a Dask scheduler"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every run"),
    seed: int | None = typer.Option(None, "--seed", help="seed of the draws (default: the file's)"),
) -> None:
    """Monte Carlo fault campaign: results.parquet (a row per run), summary.md, figures."""
    from .experiments.campaign import builtin_campaigns, check, load_campaign
    from .experiments.campaign import campaign as _campaign

    if _listed(list_, builtin_campaigns, load_campaign, name=name, **{"--runs": runs}):
        return
    if name is None:
        raise ConfigError("NAME", name, "a built-in campaign or a YAML path (or --list)")
    if runs is None:
        raise ConfigError("--runs", runs, "the number of fault draws, at least 1")
    c = load_campaign(name)
    update: dict[str, object] = {"overrides": [*c.overrides, *set_]}
    if seed is not None:
        if not 0 <= seed < 2**63:
            raise ConfigError("--seed", seed, "an integer in [0, 2^63) (the table's int64)")
        update["seed"] = seed
    c = c.model_copy(update=update)
    _jobs(jobs)
    if runs < 1:
        raise ConfigError("--runs", runs, "at least 1 draw")
    check(c)  # every controller's scenario and the fault ranges, before any output
    out_dir = ensure_output_dir(out)
    _with_progress(
        runs * len(c.controllers),
        lambda row: f"{row['controller']} draw {row['draw']}",
        lambda done: _campaign(c, out_dir, runs, jobs=jobs, dask_address=dask, on_done=done),
    )


@app.command()
def targets(
    name: str | None = typer.Argument(
        None, help="a built-in targets file (`coopmanip targets --list`) or a YAML path"
    ),
    list_: bool = typer.Option(False, "--list", help="list the built-in targets files and exit"),
    out: str = typer.Option("out/targets", "--out", help="output folder"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every run"),
    jobs: int = typer.Option(max(1, os.cpu_count() or 1), help="local parallel runs"),
) -> None:
    """A controller against its other version, scene by scene: results.csv, summary.md."""
    from .experiments.targets import builtin_targets, load_targets, plan
    from .experiments.targets import targets as _targets

    if _listed(list_, builtin_targets, load_targets, name=name, **{"--set": set_ or None}):
        return
    if name is None:
        raise ConfigError("NAME", name, "a built-in targets file or a YAML path (or --list)")
    t = load_targets(name)
    t = t.model_copy(update={"overrides": [*t.overrides, *set_]})
    _jobs(jobs)
    runs = plan(t)  # every scene validated before any output
    out_dir = ensure_output_dir(out)
    _with_progress(
        len(runs),
        lambda r: f"{r['row']} / {r['scene']}",
        lambda done: _targets(t, out_dir, jobs=jobs, on_done=done, runs=runs),
    )


@app.command()
def feasibility(
    scenario: str = typer.Argument(
        ..., help="built-in name (see `coopmanip scenarios`) or a YAML path"
    ),
    start: float | None = typer.Option(
        None, "--start", help="the fault window's start [s] (default: the first disturbance's)"
    ),
    end: float | None = typer.Option(
        None, "--end", help="the fault window's end [s] (default: the first disturbance's)"
    ),
    set_: list[str] = typer.Option([], "--set", help="override a field: key.sub=value"),
    out: str | None = typer.Option(None, "--out", help="folder for feasibility.json"),
) -> None:
    """Which joint faults the physics allows along the path: for each joint dead over the
    window, the least load factor (max |tau_j| / limit_j) of any torque that keeps the load on
    its reference (an LP per sample, coopmanip.analysis.feasibility); <= 1: allowed."""
    from .analysis.feasibility import fault_feasibility, fault_window, feasibility_table
    from .io import write_text_atomic
    from .scenario.schema import load_scenario

    sc = load_scenario(scenario, list(set_))
    _teams_reachable([sc])
    t0, t1 = fault_window(sc, start, end)
    rows = fault_feasibility(sc, t0, t1)
    typer.echo(f"{sc.name}: each joint dead over [{t0:g}, {t1:g}) s")
    typer.echo(feasibility_table(rows))
    bad = [r for r in rows if r.joint is not None and not r.allowed]
    typer.echo(
        f"{len(rows) - 1 - len(bad)} of {len(rows) - 1} joints allowed"
        + (f"; not: {', '.join(f'{r.arm}/{r.arm_joint}' for r in bad)}" if bad else "")
    )
    if out is not None:
        path = ensure_output_dir(out) / "feasibility.json"
        doc = {"scenario": sc.name, "window_s": [t0, t1], "rows": [r.as_dict() for r in rows]}
        write_text_atomic(path, json.dumps(doc, indent=1) + "\n")
        typer.echo(f"feasibility: {path}")


@app.command()
def report(
    folder: Path = typer.Argument(
        ..., help="a run, reproduction, comparison, campaign or targets folder"
    ),
) -> None:
    """One self-contained report.html (plotly, offline) from a folder's saved results."""
    from .experiments.html_report import write_report

    typer.echo(f"report: {write_report(folder)}")


@app.command("identify-friction")
def identify_friction(
    folder: Path = typer.Argument(..., help="a run folder of the adaptive rigid-chain law"),
    out: Path | None = typer.Option(None, "--out", help="friction.yaml (default: in the folder)"),
) -> None:
    """The joints' friction from a run's load-space estimate (least squares): friction.yaml and
    the --set lines that give any controller the compensation."""
    from .experiments.friction import FRICTION_FILE, identify_friction, set_lines, write_friction

    target = ensure_output_file(out or folder / FRICTION_FILE)  # (checked before the fit)
    res = identify_friction(folder)
    path = write_friction(res, target)
    typer.echo(
        f"{res['rows']} steps; the fit leaves {res['residual_rms']:.3g} of the estimate's "
        f"{res['estimate_rms']:.3g} (RMS, N and N m)"
    )
    for line in set_lines(res):
        typer.echo(f"--set '{line}'")
    typer.echo(f"friction: {path}")


@app.command()
def schema(
    section: str | None = typer.Argument(
        None, help="a dotted section (controller, plant, team.arms, disturbances, ...)"
    ),
    kind: str | None = typer.Option(None, "--kind", help="the kind of a registry section"),
) -> None:
    """Every field of a scenario (or one section): type, default, unit and description."""
    from .scenario.fields import describe

    typer.echo(describe(section, kind))


@app.command()
def publish(
    path: str = typer.Argument("README.md", help="the Markdown file whose blocks to render"),
    check: bool = typer.Option(False, "--check", help="change nothing; exit 1 if a block differs"),
) -> None:
    """Render the file's published blocks from the saved results under docs/ (no simulation)."""
    from .experiments.publish import publish as _publish

    if not Path(path).is_file():
        raise ConfigError("path", path, "an existing Markdown file")
    changed = _publish(path, check=check)
    verb = "differ from the saved results" if check else "rewritten"
    typer.echo(
        f"publish: {len(changed)} block(s) {verb}" + (f": {', '.join(changed)}" if changed else "")
    )
    if check and changed:
        raise typer.Exit(1)


@app.command()
def tune(
    scenario: str = typer.Argument(..., help="built-in name or YAML path (with disturbances)"),
    trials: int = typer.Option(..., "--trials", help="trials to add to the study"),
    out: str = typer.Option("out/tune", "--out", help="output folder"),
    param: list[str] = typer.Option([], "--param", help="key=low:high[:log] (default: per kind)"),
    set_: list[str] = typer.Option([], "--set", help="override a field of every trial"),
    storage: str | None = typer.Option(None, help="database URL (default: sqlite in OUT)"),
    study: str = typer.Option("coopmanip", help="study name (share it across processes)"),
    seed: int | None = typer.Option(None, help="sampler seed (default: random)"),
) -> None:
    """Tune gains with Optuna: best_gains.yaml (for run --gains), history.csv, history.png."""
    from .experiments.tune import parse_params
    from .experiments.tune import tune as _tune

    out_dir = ensure_output_dir(out)
    paths = _tune(scenario, trials, out_dir, tuple(set_), parse_params(param) or None, storage,
                  study, seed)  # fmt: skip
    for k, v in paths.items():
        typer.echo(f"{k}: {v}")


@app.command()
def bench(
    out: str = typer.Option("out/bench.json", "--out", help="JSON results file"),
    reps: int = typer.Option(2000, "--step-reps", help="timed repetitions of each per-step call"),
    arms: str = typer.Option("2,3,4,8", help="team sizes"),
    repeats: int = typer.Option(
        3, "--loop-runs", help="timed runs of the 10-s closed loop (median)"
    ),
) -> None:
    """Benchmarks: model update, controller step, plant step, closed loop (medians, p99)."""
    from .experiments.bench import format_table, run_benchmarks
    from .io import write_json_atomic

    try:
        ns = tuple(int(x) for x in arms.split(","))
    except ValueError:
        raise ConfigError("--arms", arms, "comma-separated team sizes, e.g. 2,3,4,8") from None
    if not all(2 <= n <= 16 for n in ns):
        raise ConfigError("--arms", arms, "team sizes from 2 to 16")
    if reps < 10 or repeats < 1:
        raise ConfigError(
            "--step-reps/--loop-runs", (reps, repeats), "--step-reps >= 10, --loop-runs >= 1"
        )
    out_file = ensure_output_file(out)
    res = run_benchmarks(ns, reps=reps, warmup=max(50, reps // 10), repeats=repeats)
    write_json_atomic(out_file, res)
    typer.echo(format_table(res))
    typer.echo(f"results: {out}")


@app.command()
def demo(out: str = typer.Option("out/demo", "--out", help="output folder")) -> None:
    """The main job on the built-in default: reproduce the paper's test bench."""
    reproduce(
        out=out,
        jobs=max(1, min(2, os.cpu_count() or 1)),
        force=False,
        report_only=False,
        set_=[],
        set_saturated=[],
    )


def _listed(list_: bool, names: Any, load: Any, **others: Any) -> bool:
    """``--list``: print each built-in file's name and the first line of its description;
    any other argument given beside it does not apply (an error)."""
    if not list_:
        return False
    for field, value in others.items():
        if value is not None:
            raise ConfigError(field, value, "nothing beside --list (it lists and exits)")
    for n in names():
        desc = (getattr(load(n), "description", "") or "").strip().splitlines()
        typer.echo(f"{n:<28} {desc[0] if desc else ''}")
    return True


def _margin_line(sc: Any) -> str:
    """The initial configuration's joint-limit margin, at the start and along the reference
    path (the IK's, coopmanip.model.ik.path_limit_margin)."""
    from .sim.build import build_team

    team, ik = build_team(sc)  # (cached)
    line = f"joint-limit margin: {ik.limit_margin_rad:.3f} rad at the start"
    if ik.path_margin_rad is not None and ik.path_margin_joint is not None:
        arm = next(i for i, sl in enumerate(team.arm_slices) if sl.stop > ik.path_margin_joint)
        j = ik.path_margin_joint - team.arm_slices[arm].start
        line += (
            f", {ik.path_margin_rad:.3f} rad along the reference path (arm {arm} joint {j}, "
            f"t = {ik.path_margin_time_s:.2f} s)"
        )
    return line


def _teams_reachable(scs: list) -> None:  # type: ignore[type-arg]
    """Solve the initial grasp of every distinct team once (the IK is cached per process), so
    that an unreachable placement is refused as bad input before any work starts."""
    from .sim.build import build_team, ik_key

    seen = set()
    for sc in scs:
        key = ik_key(sc)
        if key not in seen:
            seen.add(key)
            build_team(sc)


def _jobs(jobs: int) -> None:
    if jobs < 1:
        raise ConfigError("--jobs", jobs, "at least 1 parallel run")


def _discarded(n: int) -> None:
    typer.secho(
        f"note: {n} saved row(s) computed under other settings, other code or cut by a kill "
        "were discarded; their runs are redone",
        fg=typer.colors.YELLOW,
        err=True,
    )


EXIT_CTRL_C = 130  # typer's code for a KeyboardInterrupt (128 + SIGINT)


def main() -> None:
    """The command line, with its exit codes: 0 done, 2 bad input (the message names the field,
    its value and what is allowed), 3 a run diverged (``run``: not scored), 4 incomplete
    (interrupted, a full disk, or nothing finished to report; what was finished is kept)."""
    from .agents.lifeline import hold_on
    from .kernelcache import announce_compiles

    hold_on()  # (a child of `coopmanip agents` dies with it)
    # at exit, the interpreter's last collections walk every object of numba, LLVM, Pinocchio
    # and zenoh for cycles: 0.6-1.7 s a process, measured. Frozen objects are skipped (nothing
    # is left unwritten: every file is closed and atexit still runs; the process is ending)
    atexit.unregister(gc.freeze)  # (once, however often main runs in one process)
    atexit.register(gc.freeze)
    announce_compiles(lambda text: typer.secho(text, fg=typer.colors.CYAN, err=True))
    try:
        rc = app(standalone_mode=False)  # returns a command's typer.Exit code
        if rc == EXIT_CTRL_C:  # (typer turns Ctrl-C into this code)
            raise KeyboardInterrupt
        if isinstance(rc, int) and rc != 0:
            sys.exit(rc)
    except IncompleteError as exc:
        typer.secho(f"incomplete: {exc}", fg=typer.colors.RED, err=True)
        sys.exit(EXIT_INCOMPLETE)
    except CoopmanipError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        sys.exit(EXIT_BAD_INPUT)
    except (KeyboardInterrupt, typer.Abort):
        typer.secho(
            "interrupted: finished runs are kept; the same command resumes",
            fg=typer.colors.RED,
            err=True,
        )
        sys.exit(EXIT_INCOMPLETE)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        typer.secho(f"incomplete: {where}{exc.strerror or exc}", fg=typer.colors.RED, err=True)
        sys.exit(EXIT_INCOMPLETE)
    except typer.Exit as exc:
        if exc.exit_code == EXIT_CTRL_C:  # (typer turns Ctrl-C into Exit(130))
            typer.secho(
                "interrupted: finished runs are kept; the same command resumes",
                fg=typer.colors.RED,
                err=True,
            )
            sys.exit(EXIT_INCOMPLETE)
        sys.exit(exc.exit_code)
    except ClickException as exc:  # usage errors: typer's own message, its exit code (2)
        exc.show()
        sys.exit(exc.exit_code)


if __name__ == "__main__":
    main()
