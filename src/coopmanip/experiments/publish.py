"""``coopmanip publish``: the numbers of the README and of the manual's pages (docs/*.md)
rendered from the saved results under ``docs/``.

A published block of a Markdown file is the text between ``<!-- published: NAME -->`` and
``<!-- /published -->`` (on one line for a number inside a sentence, or over several lines
for a table or a paragraph). Each NAME is a renderer below that reads only saved results
(``docs/targets/*/targets.json``, ``docs/campaigns/*/results.parquet``,
``docs/comparison*/results.csv``, ``docs/sweeps/*/results.csv``), never a simulation, and
rounds as it states. ``coopmanip publish FILE`` rewrites every block of the file from them;
``--check`` changes nothing and exits 1 when a block differs from what the saved results say
(tests/test_published.py runs it), so that a number in a block cannot drift from the table it
cites. A block whose NAME has no renderer is an error.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, SavedFileError
from ..io import write_text_atomic
from ..saved import FLOAT_TEXT, FLOAT_TEXT_OR_EMPTY, NUM, read_csv, read_json, read_text
from .campaign import read_results

BLOCK = re.compile(r"<!-- published: ([\w:.,-]+) -->(.*?)<!-- /published -->", re.S)
#: what the renderers read of each saved file (coopmanip.saved shapes)
TARGETS = {"name": str, "held": int, "scored": int, "cells": [{"row": str, "ratios": dict}]}
FEASIBILITY = {"scenario": str, "window_s": [NUM], "rows": [{"joint": (int, type(None)),
               "peak_load_factor": NUM, "allowed": bool}]}  # fmt: skip
COMPARISON = {
    "team": str,
    "controller": str,
    "disturbance": str,
    "diverged": str,
    "rms_pos_during_m": FLOAT_TEXT_OR_EMPTY,
    "rms_att_during_rad": FLOAT_TEXT_OR_EMPTY,
}


def _whole_blocks(text: str, path: Path) -> None:
    """SavedFileError unless every block opened is closed before the next opens (an open block
    would be left as it is, and --check pass, without a word)."""
    opens = [m.start() for m in re.finditer(r"<!-- published:", text)]
    closes = [m.start() for m in re.finditer(r"<!-- /published -->", text)]
    for i, at in enumerate(opens):
        nxt = opens[i + 1] if i + 1 < len(opens) else len(text)
        if not any(at < c < nxt for c in closes):
            line = text.count("\n", 0, at) + 1
            raise SavedFileError(
                f"{path}: line {line}: a published block opened and never closed (each "
                "'<!-- published: NAME -->' ends with '<!-- /published -->')"
            )
    if len(closes) > len(opens):
        raise SavedFileError(f"{path}: a '<!-- /published -->' without its opening")


def _saved(path: Path, block: str) -> Path:
    """path, which the block renders from, or a ConfigError naming the block."""
    if not path.is_file():
        raise ConfigError("published block", block, f"saved results at {path}")
    return path


def _g(v: float, digits: int = 2) -> str:
    """v with `digits` significant digits, as the README writes numbers (0.012, 1.3, 16)."""
    if not np.isfinite(v):
        return "div"
    return f"{float(f'{v:.{digits}g}'):g}"


def _rng(vals: list[float], scale: float = 1e3, digits: int = 2) -> str:
    lo, hi = _g(min(vals) * scale, digits), _g(max(vals) * scale, digits)
    return lo if lo == hi else f"{lo}-{hi}"


# -- targets ---------------------------------------------------------------------------------


def _targets(docs: Path, name: str) -> dict[str, Any]:
    path = docs / "targets" / name / "targets.json"
    _saved(path, f"targets:{name}")
    out: dict[str, Any] = read_json(path, TARGETS, "a targets file's results")
    return out


def _values(cells: list[dict[str, Any]], suffix: str, key: str) -> list[float]:
    """The `key` entries ("ratio", "test", "reference") of every window ending in suffix."""
    return [v[key] for c in cells for k, v in c["ratios"].items()
            if k.endswith(suffix) and v[key] is not None]  # fmt: skip


def targets_table(docs: Path, name: str, link: str = "docs/") -> str:
    """One line per row of a targets file: its scenes held, the worst ratio (position and
    attitude over the scored windows) and the worst test RMS, from targets.json."""
    t = _targets(docs, name)
    cells = t["cells"]
    lines = [
        f"**{t['held']} of {t['scored']} scene claims hold** "
        f"([docs/targets/{name}]({link}targets/{name}/summary.md)).",
        "",
        "| claim | holds | worst ratio pos / att | worst test RMS [mm / mrad] |",
        "|---|---|---|---|",
    ]
    for row in dict.fromkeys(c["row"] for c in cells):
        mine = [c for c in cells if c["row"] == row and c["holds"] is not None]
        if not mine:
            continue
        ratios = {q: _values(mine, q, "ratio") for q in ("_pos", "_att")}
        rms = {q: _values(mine, q, "test") for q in ("_pos", "_att")}
        held = sum(1 for c in mine if c["holds"])
        worst = (  # (a row of absolute bounds only claims no ratio)
            f"{_g(max(ratios['_pos']))} / {_g(max(ratios['_att']))}" if ratios["_pos"] else "-"
        )
        lines.append(
            f"| {row} | {held} of {len(mine)} | {worst} | {_g(1e3 * max(rms['_pos']))} / "
            f"{_g(1e3 * max(rms['_att']))} |"
        )
    return "\n".join(lines)


def targets_held(docs: Path, name: str, link: str = "") -> str:
    t = _targets(docs, name)
    return f"{t['held']} of {t['scored']}"


def targets_cut(docs: Path, name: str, link: str = "") -> str:
    """The range of reference / test RMS (the factor the adaptation cuts the error by) over
    the disturbed late-window claims of the default law in a targets file (not the rows of
    (11b) alone), position and attitude."""
    t = _targets(docs, name)
    f = [v["reference"] / v["test"] for c in t["cells"]
         if c["holds"] is not None and not c["row"].startswith("(11b)")
         for k, v in c.get("ratios", {}).items()
         if k.startswith("late_") and c["max_ratio"] < 1 and v["test"]]  # fmt: skip
    return f"{_g(min(f))}-{_g(max(f))} x"


# -- campaigns -------------------------------------------------------------------------------


def campaign_table(docs: Path, name: str, link: str = "docs/") -> str:
    """Per controller: the share of runs survived with its 95 % bootstrap interval and the
    median RMS load position error, from results.parquet (coopmanip.experiments.campaign)."""

    from .campaign import statistics

    path = docs / "campaigns" / name / "results.parquet"
    _saved(path, f"campaign:{name}")
    rows = read_results(path)
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    st = [s for s in statistics(rows, ctrls, []) if s["kind"] == "all"]
    st.sort(key=lambda s: (-s["success_rate"], s["median_rms_pos_m"]))
    n = len(rows) // len(ctrls)
    lines = [
        f"{n} draws x {len(ctrls)} controllers = {len(rows)} runs "
        f"([docs/campaigns/{name}]({link}campaigns/{name}/summary.md)):",
        "",
        "| controller | share of faults survived within the bound (95 % CI) | median RMS [mm] |",
        "|---|---|---|",
    ]
    for s in st:
        ci = f" ({s['ci_low']:.0%}-{s['ci_high']:.0%})" if s["ci_high"] > s["ci_low"] else ""
        lines.append(
            f"| {s['controller']} | {s['success_rate']:.0%}{ci} | "
            f"{_g(1e3 * s['median_rms_pos_m'])} |"
        )
    return "\n".join(lines)


def campaign_pair(docs: Path, names: str, link: str = "docs/") -> str:
    """Two campaigns side by side ("exact,lab" folder names): per controller, the share of
    faults survived in each (95 % CI), from their results.parquet."""

    from .campaign import statistics

    pair = [n.strip() for n in names.split(",")]
    if len(pair) != 2:
        raise ConfigError("published block", f"campaign-pair:{names}", "two folder names")
    stats, sizes = [], []
    for name in pair:
        path = docs / "campaigns" / name / "results.parquet"
        _saved(path, f"campaign-pair:{name}")
        rows = read_results(path)
        ctrls = list(dict.fromkeys(r["controller"] for r in rows))
        stats.append(
            {s["controller"]: s for s in statistics(rows, ctrls, []) if s["kind"] == "all"}
        )
        sizes.append(len(rows) // len(ctrls))
    order = sorted(stats[0], key=lambda c: -stats[0][c]["success_rate"])

    def cell(s: dict[str, Any] | None) -> str:
        if s is None:
            return "-"
        ci = f" ({s['ci_low']:.0%}-{s['ci_high']:.0%})" if s["ci_high"] > s["ci_low"] else ""
        return f"{s['success_rate']:.0%}{ci}"

    lines = [
        f"| controller | [{pair[0]}]({link}campaigns/{pair[0]}/summary.md), {sizes[0]} draws "
        f"| [{pair[1]}]({link}campaigns/{pair[1]}/summary.md), {sizes[1]} draws |",
        "|---|---|---|",
    ]
    for c in order:
        lines.append(f"| {c} | {cell(stats[0].get(c))} | {cell(stats[1].get(c))} |")
    return "\n".join(lines)


def campaign_detection(docs: Path, name: str, link: str = "docs/") -> str:
    """The campaign's fault detection per detecting controller and fault kind (the share
    detected, of those isolated to the faulty joint, the median / p90 delay from the onset
    and from the fault's first effect, the median
    estimate error, the share of runs with a false alarm), from its results.parquet
    (coopmanip.experiments.campaign.detection_statistics)."""

    from .campaign import detection_statistics

    path = docs / "campaigns" / name / "results.parquet"
    _saved(path, f"campaign-detection:{name}")
    rows = read_results(path)
    if "detected" not in rows[0]:
        raise ConfigError(
            "published block", f"campaign-detection:{name}", "a campaign saved with detections"
        )
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    lines = [
        f"[docs/campaigns/{name}]({link}campaigns/{name}/summary.md), "
        f"{len(rows) // len(ctrls)} draws:",
        "",
        "| controller | fault | detected | isolated correctly | delay median / p90 [ms] | "
        "from the effect [ms] | estimate error, median [N m] | false alarms |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def share(v: float) -> str:
        return "-" if v != v else f"{v:.0%}"

    def ms(v: float) -> str:
        return "-" if v != v else _g(1e3 * v)

    for st in detection_statistics(rows, ctrls, kinds):
        e = st["median_estimate_error_nm"]
        lines.append(
            f"| {st['controller']} | {st['kind']} | {share(st['detected'])} | "
            f"{share(st['isolated_correctly'])} | {ms(st['median_delay_s'])} / "
            f"{ms(st['p90_delay_s'])} | {ms(st['median_delay_effect_s'])} / "
            f"{ms(st['p90_delay_effect_s'])} | {'-' if e != e else _g(e)} | "
            f"{share(st['false_alarm'])} |"
        )
    return "\n".join(lines)


# -- the comparison --------------------------------------------------------------------------


def _comparison(
    docs: Path, folder: str = "comparison"
) -> dict[tuple[str, str, str], dict[str, float]]:
    """(team, controller, disturbance) -> RMS over [4, 7) s (inf: diverged); with several
    seeds per cell (arms drawn per seed: coopmanip.experiments.compare), the median."""
    path = docs / folder / "results.csv"
    _saved(path, folder)
    runs: dict[tuple[str, str, str], dict[str, list[float]]] = {}
    for r in read_csv(path, COMPARISON, "a comparison's results"):
        div = r["diverged"] == "True"
        cell = runs.setdefault((r["team"], r["controller"], r["disturbance"]),
                               {"pos": [], "att": []})  # fmt: skip
        cell["pos"].append(float("inf") if div else float(r["rms_pos_during_m"]))
        cell["att"].append(float("inf") if div else float(r["rms_att_during_rad"]))
    return {k: {q: float(np.median(v)) for q, v in c.items()} for k, c in runs.items()}


def realism_table(docs: Path, folders: str = "comparison-lab", link: str = "docs/") -> str:
    """Every controller on exact arms (docs/comparison) beside the same on lab arms
    (docs/<folder>: the comparison under plant.realism=lab, the median over its seeds, each a
    set of arms) and, given a second folder ("lab,lab-compensated"), on lab arms with the
    friction compensation; the paper team, RMS load position error over [4, 7) s, undisturbed
    and under the faults the tables hold."""
    names = [f.strip() for f in folders.split(",")]
    folder = names[0]
    exact, lab = _comparison(docs), _comparison(docs, folder)
    comp = _comparison(docs, names[1]) if len(names) > 1 else None
    team = "paper"
    dists = [d for d in ("none", "saturation", "joint-free", "torque-bias", "wrench")
             if (team, "A-base", d) in lab]  # fmt: skip
    ctrls = list(dict.fromkeys(k[1] for k in lab if k[0] == team))
    rows = read_csv(docs / folder / "results.csv", {**COMPARISON, "seed": str}, "a comparison")
    seeds = len({r["seed"] for r in rows})
    what = "exact / lab / lab compensated" if comp else "exact / lab"
    head = " | ".join(f"{d}: {what}" for d in dists)
    extra = (
        f", lab arms with the identified friction compensation ([docs/{names[1]}]"
        f"({link}{names[1]}/summary.md))"
        if comp
        else ""
    )
    lines = [
        f"RMS load position error over [4, 7) s [mm], paper team, exact arms / lab arms (the "
        f"median of {seeds} sets of arms; [docs/comparison]({link}comparison/summary.md), "
        f"[docs/{folder}]({link}{folder}/summary.md)){extra}; div: diverged:",
        "",
        f"| controller | {head} |",
        "|---|" + "---|" * len(dists),
    ]
    for c in ctrls:
        cells = []
        for d in dists:
            e = exact.get((team, c, d), {}).get("pos", float("nan"))
            x = lab[(team, c, d)]["pos"]
            text = f"{_g(1e3 * e)} / {_g(1e3 * x)}"
            if comp is not None:
                y = comp.get((team, c, d), {}).get("pos", float("nan"))
                text += f" / {_g(1e3 * y)}"
            cells.append(text)
        lines.append(f"| {c} | {' | '.join(cells)} |")
    return "\n".join(lines)


TEAMS = ("paper", "trio", "quad", "mixed")


def comparison_facts(docs: Path) -> str:
    """The comparison's findings in words, every number computed from results.csv (RMS over
    [4, 7) s, mm / mrad, two significant digits)."""
    c = _comparison(docs)
    dists = sorted({k[2] for k in c})
    ours = {k[1] for k in c if k[1].startswith("RC-")}
    others = sorted({k[1] for k in c} - ours)

    def v(team: str, ctrl: str, dist: str, q: str = "pos") -> float:
        return c[(team, ctrl, dist)][q]

    cells = [(t, d) for t in TEAMS for d in dists]
    better_pos = sum(v(t, "A-adaptive", d) < v(t, "A-base", d) for t, d in cells)
    better_att = sum(v(t, "A-adaptive", d, "att") < v(t, "A-base", d, "att") for t, d in cells)
    div_adapt = {t: sum(not np.isfinite(v(t, "A-adaptive", d)) for d in dists) for t in TEAMS}
    div_txt = ", ".join(f"{k} of {len(dists)} on {t}" for t, k in div_adapt.items() if k)
    addressed = ("torque-bias", "wrench", "wrench-pulsed")
    rc = [v(t, "RC-adaptive", d) for t in TEAMS for d in addressed]
    best_other = [min(v(t, o, d) for o in others) for t in TEAMS for d in addressed]
    sensed = [v(t, "RC-adaptive+sensed", d, q) for t in TEAMS
              for d in ("saturation", "joint-free") for q in ("pos",)]  # fmt: skip
    sensed_att = [v(t, "RC-adaptive+sensed", d, "att") for t in TEAMS
                  for d in ("saturation", "joint-free")]  # fmt: skip
    pay_rc = [v(t, "RC-adaptive", "payload+50%") for t in TEAMS]
    pay_dec = [v(t, "decentralized", "payload+50%") for t in TEAMS]
    rc_lock = [v(t, k, "joint-locked") for t in TEAMS for k in ("RC-base", "RC-adaptive")]
    a_lock = [v(t, "A-base", "joint-locked") for t in TEAMS]
    rc_coll = [v(t, k, "collision") for t in TEAMS for k in ("RC-base", "RC-adaptive")]
    a_coll = [v(t, "A-base", "collision") for t in TEAMS]
    worse = sum(v(t, k, d) > v(t, "A-base", d) for t in TEAMS for d in ("joint-locked",
                "collision") for k in ("RC-base", "RC-adaptive"))  # fmt: skip
    sat = [_g(1e3 * v(t, "A-base", "saturation")) for t in ("paper", "trio", "quad")]
    return (
        f"Case A *adaptive* is better than case A base on position in {better_pos} of "
        f"{len(cells)} cells (team x disturbance) and on attitude in {better_att}, and "
        f"diverges in {sum(div_adapt.values())} ({div_txt or 'none'}). The traditional "
        f"computed-torque controller tracks the undisturbed reference to "
        f"{_g(1e3 * v('paper', 'traditional', 'none'))} mm; case A base beats it on position "
        f"under a locked joint ({_g(1e3 * v('paper', 'A-base', 'joint-locked'))} vs "
        f"{_g(1e3 * v('paper', 'traditional', 'joint-locked'))} mm, paper team) and the "
        f"collision ({_g(1e3 * v('paper', 'A-base', 'collision'))} vs "
        f"{_g(1e3 * v('paper', 'traditional', 'collision'))} mm). Case A base under the "
        f"saturation: {', '.join(sat)} mm for 2, 3, 4 arms, "
        f"{_g(1e3 * v('mixed', 'A-base', 'saturation'))} mm on the mixed team. The rigid-chain "
        f"adaptive law with the sensed allocation holds the saturation and the dead joint at "
        f"{_rng(sensed)} mm / {_rng(sensed_att)} mrad on every team; alone it holds the torque "
        f"bias and the constant and pulsed wrench at {_rng(rc)} mm, against {_rng(best_other)} "
        f"mm for the best of the other controllers in each cell, and the +50 % payload at "
        f"{_rng(pay_rc)} mm (the decentralized controller, which estimates the load's mass "
        f"and inertia: {_rng(pay_dec)} mm). Not addressed by it: a locked joint and the "
        f"collision, where the rigid-chain law, base or adaptive, is worse than case A base on "
        f"position in {worse} of 16 cells (team x fault x law; {_rng(rc_lock)} against "
        f"{_rng(a_lock)} mm under the locked joint, {_rng(rc_coll)} against {_rng(a_coll)} mm "
        f"in the collision, over the four teams)."
    )


# -- sweeps ----------------------------------------------------------------------------------


def saturation_sweep(docs: Path, name: str, link: str = "") -> str:
    """Position error during / before the window at each limit of a saturation-limit sweep,
    and the smallest limit from which the error during is that of the largest limit."""
    path = docs / "sweeps" / name / "results.csv"
    _saved(path, f"sweep:{name}")
    cols = ("disturbances.0.limit_nm", "rms_pos_during_m", "rms_pos_before_m")
    rows = read_csv(path, dict.fromkeys(cols, FLOAT_TEXT), "a saturation-limit sweep")
    rows.sort(key=lambda r: float(r["disturbances.0.limit_nm"]))
    lim = [float(r["disturbances.0.limit_nm"]) for r in rows]
    during = [float(r["rms_pos_during_m"]) for r in rows]
    before = [float(r["rms_pos_before_m"]) for r in rows]
    free = next(i for i in range(len(rows)) if abs(during[i] - during[-1]) <= 1e-9 * during[-1])
    parts = [f"{_g(d / b)} x at {lim[i]:g}" for i, (d, b) in enumerate(zip(during, before,
             strict=True)) if i < free]  # fmt: skip
    return (
        f"{', '.join(parts)} N m, and from {lim[free]:g} N m on the value of a limit that "
        f"never binds ({_g(1e3 * during[free])} mm, {_g(during[free] / before[free])} x)"
    )


def mutant_count(docs: Path) -> str:
    """How many mutants the suite's catalogue (tools/mutants.yaml beside docs/) holds."""
    from ..io import load_yaml

    path = docs.parent / "tools" / "mutants.yaml"
    if not path.is_file():
        raise ConfigError("published block", "mutants", f"the catalogue at {path}")
    return str(len(load_yaml(path.read_text())))


def feasibility_summary(docs: Path, names: str, link: str = "docs/") -> str:
    """Per saved LP (docs/feasibility/NAME/feasibility.json, coopmanip feasibility): the
    window, the healthy team's peak load factor, the hardest dead joint's, and how many
    joints the physics allows to die."""
    lines = [
        "| scene | window [s] | healthy s* | hardest dead joint (arm / joint): s* | allowed |",
        "|---|---|---|---|---|",
    ]
    for name in (n.strip() for n in names.split(",")):
        path = _saved(docs / "feasibility" / name / "feasibility.json", f"feasibility:{name}")
        doc = read_json(path, FEASIBILITY, "a saved feasibility LP")
        rows = doc["rows"]
        healthy = next(r for r in rows if r["joint"] is None)
        dead = [r for r in rows if r["joint"] is not None]
        worst = max(dead, key=lambda r: r["peak_load_factor"])
        t0, t1 = doc["window_s"]
        lines.append(
            f"| [{doc['scenario']}]({link}feasibility/{name}/feasibility.json) | "
            f"[{t0:g}, {t1:g}) | {healthy['peak_load_factor']:.2f} | {worst['arm']} / "
            f"{worst['arm_joint']}: {worst['peak_load_factor']:.2f} | "
            f"{sum(r['allowed'] for r in dead)} of {len(dead)} |"
        )
    return "\n".join(lines)


def scenario_reference() -> str:
    """Every field of a scenario, section by section: the schema's own reference
    (coopmanip.scenario.fields.reference), so the manual's page is never behind it."""
    from ..scenario.fields import reference

    return reference()


def fault_states() -> str:
    """The fault estimator's states and transitions (fault_observer.Phase, TRANSITIONS): the
    theory page's table is the code's."""
    from ..control.allocation.fault_observer import PHASE_MEANS, TRANSITIONS

    lines = ["| state | what the estimator does |", "|---|---|"]
    lines += [f"| {p.name} | {means} |" for p, means in PHASE_MEANS.items()]
    lines += ["", "| from | to | when (where it is decided) |", "|---|---|---|"]
    lines += [f"| {a.name} | {b.name} | {why} |" for (a, b), why in TRANSITIONS.items()]
    return "\n".join(lines)


RENDERERS: dict[str, Callable[[Path, str, str], str]] = {
    "schema": lambda docs, _, __: scenario_reference(),
    "fault-states": lambda docs, _, __: fault_states(),
    "feasibility": feasibility_summary,
    "mutants": lambda docs, _, __: mutant_count(docs),
    "targets": targets_table,
    "targets-held": targets_held,
    "targets-cut": targets_cut,
    "campaign": campaign_table,
    "campaign-pair": campaign_pair,
    "campaign-detection": campaign_detection,
    "comparison": lambda docs, _, __: comparison_facts(docs),
    "sweep-saturation": saturation_sweep,
    "realism": lambda docs, arg, link: realism_table(docs, arg or "comparison-lab", link),
}


def render(name: str, docs: Path, link: str = "docs/") -> str:
    """The block NAME from the saved results under docs; ``link``: how a rendered link reaches
    docs/ from the page it goes into ("docs/" from the README, "" from a page of docs/)."""
    kind, _, arg = name.partition(":")
    if kind not in RENDERERS:
        raise ConfigError("published block", name, f"one of {sorted(RENDERERS)} (':' argument)")
    return RENDERERS[kind](docs, arg, link)


def publish(path: str | Path, check: bool = False) -> list[str]:
    """Rewrite every published block of the file at path from the saved results of the
    ``docs`` folder (beside it, or the file's own folder for a page of docs/); returns the
    names of the blocks that differed (check: without writing)."""
    p = Path(path)
    in_docs = p.parent.name == "docs"
    docs = p.parent if in_docs else p.parent / "docs"  # a page of docs/, or the README
    link = "" if in_docs else "docs/"
    text = read_text(p, "a Markdown page")
    _whole_blocks(text, p)
    changed: list[str] = []

    def sub(m: re.Match[str]) -> str:
        name, old = m.group(1), m.group(2)
        try:
            body = render(name, docs, link)
        except (KeyError, IndexError, StopIteration, ValueError, ZeroDivisionError) as exc:
            if isinstance(exc, ConfigError):
                raise
            raise SavedFileError(
                f"{p}: the block {name!r} cannot be rendered from the saved results under "
                f"{docs}: they lack what it reads ({type(exc).__name__}: {exc})"
            ) from None
        new = f"\n{body}\n" if "\n" in old else body
        if new != old:
            changed.append(name)
        return f"<!-- published: {name} -->{new}<!-- /published -->"

    out = BLOCK.sub(sub, text)
    if changed and not check:
        write_text_atomic(p, out)
    return changed
