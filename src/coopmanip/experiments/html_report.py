"""``coopmanip report DIR``: one self-contained ``DIR/report.html`` for a run, reproduction,
comparison, campaign or targets folder, made from the saved results alone.

The page embeds plotly.js (no CDN: it opens offline) and draws the figures people look at:
for a run the load errors with every disturbance window shaded and named, the disturbed
joint's torque against its limits and the bounds in force, the internal wrench commanded and
measured, the estimates the controller declares (against the true load wrench where the run
had one), and its metrics per window; for a campaign the ECDF of the error per controller and
the success rates with their intervals; for a comparison the error per controller and
disturbance, per team; for targets and a reproduction their claims. Every number in a table
carries ``data-key`` and ``data-value`` (the unrounded saved value), so a test in a real
browser holds the page to metrics.json / results.parquet (tests/test_report.py).
"""

from __future__ import annotations

import csv
import html
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CoopmanipError
from ..io import write_text_atomic
from ..saved import BOOL_OR_NONE, NUM, NUM_OR_NONE, read_csv, read_json

KINDS = ("run", "reproduction", "comparison", "campaign", "targets")
#: what each section reads of its saved files (coopmanip.saved shapes)
RUN_SERIES = ("tau_cmd", "tau_sent", "tau_lo", "tau_hi", "u_hat", "load_wrench_ext")
COMPARISON_COLUMNS = ("team", "controller", "disturbance", "diverged", "rms_pos_during_m")
TARGETS_SHAPE = {
    "name": str, "held": int, "scored": int,
    "cells": [{"row": str, "scene": str, "holds": BOOL_OR_NONE, "worst_ratio": NUM_OR_NONE,
               "max_ratio": NUM}],
}  # fmt: skip
CLAIMS_SHAPE = {"claims": [{"id": str, "statement": str, "holds": bool, "values": dict}]}


def folder_kind(folder: Path) -> str:
    """Which kind of saved results a folder holds (KINDS)."""
    if (folder / "log.npz").is_file() and (folder / "metrics.json").is_file():
        return "run"
    if (folder / "claims.json").is_file():
        return "reproduction"
    if (folder / "targets.json").is_file():
        return "targets"
    if (folder / "results.parquet").is_file():
        return "campaign"
    if (folder / "results.csv").is_file():
        with open(folder / "results.csv", newline="") as f:
            head = next(csv.reader(f), [])
        if {"team", "controller", "disturbance"} <= set(head):
            return "comparison"
    raise CoopmanipError(
        f"{folder} holds no saved results to report (a run, reproduction, comparison, "
        "campaign or targets folder)"
    )


def _fig(fig: Any, name: str) -> str:
    fig.update_layout(template="plotly_white", margin=dict(l=60, r=20, t=40, b=40), height=360)
    body: str = fig.to_html(full_html=False, include_plotlyjs=False, div_id=f"plot-{name}")
    return f'<section class="figure">{body}</section>'


def _num(v: Any, scale: float = 1.0, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{float(v) * scale:.{digits}g}"


def _table(head: list[str], rows: list[list[Any]], cls: str) -> str:
    """A table whose numeric cells are (key, value, scale): shown scaled, the saved value in
    data-value."""
    out = [f'<table class="{cls}"><thead><tr>']
    out += [f"<th>{html.escape(h)}</th>" for h in head]
    out.append("</tr></thead><tbody>")
    for r in rows:
        out.append("<tr>")
        for c in r:
            if isinstance(c, tuple):
                key, v, scale = c
                val = "" if v is None else repr(float(v))
                out.append(
                    f'<td data-key="{html.escape(key)}" data-value="{val}">{_num(v, scale)}</td>'
                )
            else:
                out.append(f"<td>{html.escape(str(c))}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _shade(fig: Any, windows: list[Any], rows: int = 0) -> None:
    """Every disturbance window shaded (in each of ``rows`` stacked subplots, or the one plot)
    and named above the plot."""
    for kind, t0, t1 in windows:
        shade = dict(x0=t0, x1=t1, fillcolor="orange", opacity=0.18, line_width=0)
        for r in range(1, rows + 1) if rows else [None]:
            fig.add_vrect(**shade, **({} if r is None else {"row": r, "col": 1}))
        fig.add_annotation(x=(t0 + t1) / 2, y=1.02, xref="x", yref="paper", text=kind,
                           showarrow=False, font=dict(size=10, color="#b35900"))  # fmt: skip


def run_sections(folder: Path) -> tuple[str, list[str]]:
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from ..analysis.figures import joint_label, run_title
    from ..analysis.metrics import ERROR_SERIES, error_series
    from ..analysis.runfolder import read_run

    run = read_run(folder, (*ERROR_SERIES, *RUN_SERIES), "the run report", metrics=True)
    log, metrics = run.log, run.metrics or {}
    m, t = log.meta, log["t"]
    es = error_series(log)
    windows = [tuple(w) for w in m.get("disturbance_windows", [])]
    out = []
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08)
    fig.add_trace(go.Scatter(x=t, y=es["pos"] * 1e3, name="position [mm]"), row=1, col=1)
    fig.add_trace(go.Scatter(x=t, y=es["att"] * 1e3, name="attitude [mrad]"), row=2, col=1)
    fig.update_yaxes(title_text="position error [mm]", row=1, col=1)
    fig.update_yaxes(title_text="attitude error [mrad]", row=2, col=1)
    fig.update_xaxes(title_text="t [s]", row=2, col=1)
    _shade(fig, windows, 2)
    fig.update_layout(title="load pose error (disturbance windows shaded)", height=480)
    out.append(_fig(fig, "errors"))
    faults = m.get("fault_joints", []) or [s[0] for s in m.get("saturations", [])] or [0]
    k = int(faults[0])
    name = joint_label(m, k)
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=t, y=log["tau_cmd"][:, k], name="commanded"))
    fig.add_trace(go.Scatter(x=t, y=log["tau_sent"][:, k], name="sent"))
    fig.add_trace(
        go.Scatter(x=t, y=log["tau_applied"][:, k], name="applied", line=dict(dash="dash"))
    )
    for side, key in (("upper", "tau_hi"), ("lower", "tau_lo")):
        bound = go.Scatter(x=t, y=log[key][:, k], name=f"{side} bound in force",
                           line=dict(color="gray", dash="dot"))  # fmt: skip
        fig.add_trace(bound)
    _shade(fig, windows)
    fig.update_layout(
        title=f"{name}: torque [N m] against the bounds in force",
        xaxis_title="t [s]",
        yaxis_title="N m",
    )
    out.append(_fig(fig, "torque"))
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=t, y=es["internal_cmd"], name="commanded |P_G h_c + N_G z|"))
    fig.add_trace(go.Scatter(x=t, y=es["internal_meas"], name="measured |P_G h|"))
    _shade(fig, windows)
    fig.update_layout(title="internal wrench, commanded and measured", xaxis_title="t [s]")
    out.append(_fig(fig, "internal"))
    groups = [g for g in m.get("estimate_groups", []) if g[2] > g[1]]
    if groups:
        fig = go.Figure()
        for label, a, b in groups:
            fig.add_trace(
                go.Scatter(
                    x=t, y=np.linalg.norm(log["u_hat"][:, a:b], axis=1), name=f"estimate {label}"
                )
            )
        ext = log["load_wrench_ext"]
        if np.abs(ext).max() > 0:  # the truth where the run had a load wrench
            fig.add_trace(
                go.Scatter(
                    x=t,
                    y=np.linalg.norm(ext[:, :3], axis=1),
                    name="true load force [N]",
                    line=dict(dash="dash"),
                )
            )
            fig.add_trace(
                go.Scatter(
                    x=t,
                    y=np.linalg.norm(ext[:, 3:], axis=1),
                    name="true load moment [N m]",
                    line=dict(dash="dash"),
                )
            )
        fig.update_layout(title="estimates the controller declares", xaxis_title="t [s]")
        out.append(_fig(fig, "estimates"))
    rows = []
    for w, v in metrics.get("windows", {}).items():
        rows.append(
            [
                f"{w} [{v['t0']:g}, {v['t1']:g})",
                (f"windows.{w}.rms_pos_error_m", v["rms_pos_error_m"], 1e3),
                (f"windows.{w}.peak_pos_error_m", v["peak_pos_error_m"], 1e3),
                (f"windows.{w}.rms_att_error_rad", v["rms_att_error_rad"], 1e3),
                (f"windows.{w}.peak_att_error_rad", v["peak_att_error_rad"], 1e3),
            ]
        )
    if rows:
        out.append(
            "<h2>metrics per window</h2>"
            + _table(
                [
                    "window [s]",
                    "RMS position [mm]",
                    "peak position [mm]",
                    "RMS attitude [mrad]",
                    "peak attitude [mrad]",
                ],
                rows,
                "metrics",
            )
        )
    if metrics.get("diverged"):
        out.insert(
            0,
            f'<p class="diverged">diverged at t = {metrics.get("diverged_at_s")} s: '
            f"{html.escape(str(metrics.get('diverged_where')))} (not scored)</p>",
        )
    return run_title(m), out


def campaign_sections(folder: Path) -> tuple[str, list[str]]:
    import plotly.graph_objects as go

    from .campaign import read_results, statistics

    rows = read_results(folder / "results.parquet")
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    fig = go.Figure()
    for c in ctrls:
        err = np.sort(
            [r["rms_pos_m"] for r in rows if r["controller"] == c and r["rms_pos_m"] is not None]
        )
        n = sum(1 for r in rows if r["controller"] == c)
        fig.add_trace(
            go.Scatter(
                x=err * 1e3, y=np.arange(1, len(err) + 1) / n, name=c, mode="lines", line_shape="hv"
            )
        )
    fig.update_layout(
        title="ECDF of the RMS load position error per controller (diverged runs never reach 1)",
        xaxis_type="log",
        xaxis_title="RMS [mm]",
        yaxis_title="share of runs",
    )
    out = [_fig(fig, "ecdf")]
    st = statistics(rows, ctrls, kinds)
    fig = go.Figure()
    for kind in ("all", *kinds):
        sel = [s for s in st if s["kind"] == kind]
        fig.add_trace(
            go.Bar(
                x=[s["controller"] for s in sel],
                y=[s["success_rate"] for s in sel],
                name=kind,
                error_y=dict(
                    type="data",
                    symmetric=False,
                    array=[s["ci_high"] - s["success_rate"] for s in sel],
                    arrayminus=[s["success_rate"] - s["ci_low"] for s in sel],
                ),
            )
        )
    fig.update_layout(
        title="success rate with its 95 % bootstrap interval",
        barmode="group",
        yaxis_title="share survived",
    )
    out.append(_fig(fig, "success"))
    table = [
        [
            s["controller"],
            s["kind"],
            str(s["runs"]),
            (f"{s['controller']}.{s['kind']}.success_rate", s["success_rate"], 100),
            (f"{s['controller']}.{s['kind']}.ci_low", s["ci_low"], 100),
            (f"{s['controller']}.{s['kind']}.ci_high", s["ci_high"], 100),
            (f"{s['controller']}.{s['kind']}.median_rms_pos_m", s["median_rms_pos_m"], 1e3),
        ]
        for s in st
    ]
    out.append(
        "<h2>success per controller and fault kind</h2>"
        + _table(
            [
                "controller",
                "fault",
                "runs",
                "success [%]",
                "CI low [%]",
                "CI high [%]",
                "median RMS [mm]",
            ],
            table,
            "campaign",
        )
    )
    return f"campaign {rows[0].get('campaign', folder.name)}: {len(rows)} runs", out


def comparison_sections(folder: Path) -> tuple[str, list[str]]:
    import plotly.graph_objects as go

    rows = read_csv(folder / "results.csv", COMPARISON_COLUMNS, "a comparison's results")
    teams = list(dict.fromkeys(r["team"] for r in rows))
    out = []
    for team in teams:
        mine = [r for r in rows if r["team"] == team]
        ctrls = list(dict.fromkeys(r["controller"] for r in mine))
        dists = list(dict.fromkeys(r["disturbance"] for r in mine))
        z = np.full((len(ctrls), len(dists)), np.nan)
        for r in mine:
            if r["diverged"] != "True" and r["rms_pos_during_m"] not in ("", None):
                z[ctrls.index(r["controller"]), dists.index(r["disturbance"])] = np.log10(
                    max(float(r["rms_pos_during_m"]) * 1e3, 1e-4)
                )
        fig = go.Figure(
            go.Heatmap(
                z=z,
                x=dists,
                y=ctrls,
                colorscale="Viridis",
                zmin=-2,
                zmax=2,
                colorbar=dict(title="log10 mm"),
                hovertemplate="%{y} / %{x}: 10^%{z:.2f} mm<extra></extra>",
            )
        )
        fig.update_layout(
            title=f"team {team}: RMS load position error during the disturbance (blank: diverged)",
            height=520,
            yaxis_autorange="reversed",
        )
        out.append(_fig(fig, f"team-{team}"))
    return "comparison", out


def targets_sections(folder: Path) -> tuple[str, list[str]]:
    t = read_json(folder / "targets.json", TARGETS_SHAPE, "a targets file's results")
    rows = []
    for c in t["cells"]:
        worst = c.get("worst_ratio")
        rows.append(
            [
                c["row"],
                c["scene"],
                "not run" if c["holds"] is None else ("yes" if c["holds"] else "no"),
                (f"{c['row']}/{c['scene']}.worst_ratio", worst, 1),
                (f"{c['row']}/{c['scene']}.max_ratio", c["max_ratio"], 1),
            ]
        )
    head = f"<p><b>{t['held']} of {t['scored']} scene claims hold.</b></p>"
    return f"targets: {t['name']}", [
        head + _table(["claim", "scene", "holds", "worst ratio", "bound"], rows, "targets")
    ]


def reproduction_sections(folder: Path) -> tuple[str, list[str]]:
    d = read_json(folder / "claims.json", CLAIMS_SHAPE, "a reproduction's claims")
    rows = []
    for c in d["claims"]:
        vals = "; ".join(f"{k} = {_num(v, 1e3)}e-3" for k, v in c.get("values", {}).items())
        rows.append([c["id"], c["statement"], "yes" if c["holds"] else "no", vals])
    held = sum(1 for c in d["claims"] if c["holds"])
    return "the paper's Section IV reproduced", [
        f"<p><b>{held} of {len(d['claims'])} claims hold.</b></p>"
        + _table(["claim", "statement", "holds", "measured"], rows, "claims")
    ]


SECTIONS = {
    "run": run_sections,
    "campaign": campaign_sections,
    "comparison": comparison_sections,
    "targets": targets_sections,
    "reproduction": reproduction_sections,
}

CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;
padding:3px 8px;text-align:right}th{background:#f3f3f3}td:first-child,td:nth-child(2){
text-align:left}.diverged{color:#b00;font-weight:bold}"""


def write_report(folder: str | Path) -> Path:
    """DIR/report.html for the saved results of a folder (module docstring)."""
    from plotly.offline import get_plotlyjs

    d = Path(folder)
    if not d.is_dir():
        raise CoopmanipError(f"{d} is not a folder of saved results")
    kind = folder_kind(d)
    title, sections = SECTIONS[kind](d)
    page = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{CSS}</style><script>{get_plotlyjs()}</script></head><body>"
        f"<h1>{html.escape(title)}</h1><p class='kind'>{kind} report of "
        f"<code>{html.escape(str(d))}</code>, from its saved results</p>"
        + "".join(sections)
        + "</body></html>"
    )
    return write_text_atomic(d / "report.html", page)
