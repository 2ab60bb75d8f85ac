"""Figures, drawn from saved logs only (``coopmanip plot DIR`` redraws them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io import savefig_atomic  # noqa: E402
from .metrics import error_series  # noqa: E402
from .report import table_cell  # noqa: E402

SHADE = dict(color="orange", alpha=0.18, lw=0)


def _shade(ax: Any, log: Any) -> None:
    for _, t0, t1 in log.meta.get("disturbance_windows", []):
        ax.axvspan(t0, t1, **SHADE)


def joint_label(meta: dict[str, Any], k: int) -> str:
    """'arm i joint j' (1-based, as in the paper) of the team's joint index k."""
    starts = list(meta.get("arm_starts", [0]))
    arm = max(i for i, a in enumerate(starts) if a <= k)
    return f"arm {arm + 1} joint {k - starts[arm] + 1}"


def run_title(meta: dict[str, Any]) -> str:
    """What ran: the scenario, the controller (the paper's case and reading where it is the
    paper's law) and the allocation layer."""
    kind = meta.get("controller", "framework")
    if kind == "framework":
        law = f"case {str(meta.get('case')).upper()} " + (
            f"adaptive ({meta.get('gamma_d_reading')} Gamma_d)" if meta.get("adaptive") else "base"
        )
    else:
        law = kind.replace("_", "-") + (
            "" if meta.get("adaptive") is None else (" adaptive" if meta["adaptive"] else " base")
        )
    alloc = meta.get("allocation", "none")
    title = f"{meta.get('scenario')}: {law}" + ("" if alloc in (None, "none") else f" + {alloc}")
    if meta.get("diverged"):
        title += f" - DIVERGED at {meta.get('diverged_at_s'):.3f} s"
    return title


#: the series run_figure reads beside error_series's (a saved log is asked for them)
FIGURE_SERIES = ("tau_cmd", "tau_sent", "tau_applied", "u_hat")


def run_figure(log: Any, path: str | Path) -> Path:
    """One run: load position and attitude errors, the estimates the controller declares
    (Controller.estimate_groups; no panel when it estimates nothing), and the torque of the
    disturbed joint (commanded, applied, and the bounds in force), disturbance windows shaded."""
    from matplotlib.patches import Patch

    es = error_series(log)
    t = log["t"]
    m = log.meta
    groups = [g for g in m.get("estimate_groups", []) if g[2] > g[1]]
    rows = 3 + bool(groups)
    fig, ax = plt.subplots(rows, 1, figsize=(8, 2.3 * rows), sharex=True)
    ax[0].plot(t, es["pos"] * 1e3, label="position")
    ax[0].set_ylabel("load position\nerror [mm]")
    ax[1].plot(t, es["att"] * 1e3)
    ax[1].set_ylabel("load attitude\nerror [mrad]")
    if groups:
        for label, a, b in groups:
            ax[2].plot(t, np.linalg.norm(log["u_hat"][:, a:b], axis=1), label=label)
        ax[2].set_ylabel("estimates")
        ax[2].legend(loc="upper left", fontsize=7)
    faults = m.get("fault_joints", [])
    sats = m.get("saturations", [])
    k = faults[0] if faults else (sats[0][0] if sats else 0)
    name = joint_label(m, k)
    tq = ax[-1]
    tq.plot(t, log["tau_cmd"][:, k], label=f"{name}: commanded")
    if m.get("allocation") not in (None, "none"):
        tq.plot(t, log["tau_sent"][:, k], label=f"{name}: sent (allocated)")
    tq.plot(t, log["tau_applied"][:, k], "--", label=f"{name}: applied")
    if "tau_hi" in log.data and np.isfinite(log["tau_hi"][:, k]).any():
        hi = log["tau_hi"][:, k]
        if np.ptp(hi) > 0:  # bounds that change (the allocation's, a fault's)
            tq.plot(t, hi, ":", color="gray", lw=1, label="bounds in force")
            tq.plot(t, -hi, ":", color="gray", lw=1)
    tq.set_ylabel("torque [N m]")
    tq.set_xlabel("t [s]")
    tq.legend(loc="upper left", fontsize=7)
    for a in ax:
        _shade(a, log)
        a.grid(alpha=0.3)
    if m.get("disturbance_windows"):
        kinds = sorted({w[0] for w in m["disturbance_windows"]})
        band = Patch(color="orange", alpha=0.18, lw=0, label=f"{', '.join(kinds)} (window)")
        ax[0].legend(handles=[band], loc="upper left", fontsize=7)
    fig.suptitle(run_title(m))
    fig.tight_layout()
    out = savefig_atomic(fig, path, dpi=110)
    plt.close(fig)
    return out


def fig3(logs: dict[str, Any], path: str | Path) -> Path:
    """In the spirit of the paper's Fig. 3: per case (columns), base against adaptive: load
    position and attitude errors, the estimates d^ and delta^, the saturated joint's torque.
    ``logs`` maps "a-base", "a-adaptive", "b-base", "b-adaptive" to run logs."""
    fig, ax = plt.subplots(5, 2, figsize=(12, 12), sharex=True)
    for col, case in enumerate("ab"):
        for mode, style in (("base", "-"), ("adaptive", "-")):
            key = f"{case}-{mode}"
            if key not in logs:
                continue
            log = logs[key]
            es = error_series(log)
            t = log["t"]
            n6 = 6 * int(log.meta["n_arms"])
            lab = mode + (" (diverged)" if log.meta.get("diverged") else "")
            ax[0, col].plot(t, es["pos"] * 1e3, style, label=lab)
            ax[1, col].plot(t, es["att"] * 1e3, style, label=lab)
            if mode == "adaptive":
                ax[2, col].plot(t, np.linalg.norm(log["u_hat"][:, :n6], axis=1), label="|d^|")
                ax[3, col].plot(t, np.linalg.norm(log["u_hat"][:, n6:], axis=1), label="|delta^|")
            sats = log.meta.get("saturations", [])
            k = sats[0][0] if sats else 2
            ax[4, col].plot(t, log["tau_cmd"][:, k], label=f"{mode}: commanded")
            ax[4, col].plot(t, log["tau_applied"][:, k], "--", label=f"{mode}: applied")
        ax[0, col].set_title(f"Case {case.upper()}")
        ax[0, col].set_ylabel("|e_p| load [mm]")
        ax[1, col].set_ylabel("attitude error [mrad]")
        ax[2, col].set_ylabel("|d^| (adaptive)")
        ax[3, col].set_ylabel("|delta^| (adaptive)")
        ax[4, col].set_ylabel("joint 3, arm 1 [N m]")
        ax[4, col].set_xlabel("t [s]")
        for r in range(5):
            a = ax[r, col]
            if logs:
                _shade(a, next(iter(logs.values())))
            a.grid(alpha=0.3)
            if a.lines:
                a.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    out = savefig_atomic(fig, path, dpi=100)
    plt.close(fig)
    return out


def cell_label(v: float) -> str:
    """A heat-map cell's number in at most four characters: 0.0088 -> .009, 0.23 -> .23,
    1.34 -> 1.3, 22.4 -> 22, 133.8 -> 134, 1234 -> 1.2k."""
    if v >= 999.5:
        return f"{v / 1e3:.2g}k"
    if v >= 9.95:
        return f"{v:.0f}"
    if v >= 0.995:
        return f"{v:.1f}".rstrip("0").rstrip(".")
    text = f"{v:.2f}" if v >= 0.0995 else f"{v:.3f}"
    return text.lstrip("0")


def compare_figure(
    rows: list[dict[str, str]],
    controllers: list[str],
    disturbances: list[str],
    teams: list[str],
    path: str | Path,
) -> Path:
    """Heat maps, one per team: log10 RMS load position error during the disturbance, per
    controller (rows) and disturbance (columns); crossed cells diverged."""
    width = 0.62 * len(disturbances) + 0.6  # a cell wide enough for its label
    fig, axes = plt.subplots(
        1,
        len(teams),
        figsize=(width * len(teams) + 2.5, 0.5 * len(controllers) + 2.5),
        squeeze=False,
    )
    for ax, team in zip(axes[0], teams, strict=True):
        M = np.full((len(controllers), len(disturbances)), np.nan)
        div = np.zeros_like(M, dtype=bool)
        for i, c in enumerate(controllers):
            for j, d in enumerate(disturbances):
                r = table_cell(rows, team, c, d)
                if r is None:
                    continue
                if r["diverged"] == "True":
                    div[i, j] = True
                else:
                    M[i, j] = np.log10(max(float(r["rms_pos_during_m"]) * 1e3, 1e-4))
        im = ax.imshow(M, cmap="viridis", vmin=-2, vmax=2, aspect="auto")
        for i, j in zip(*np.nonzero(div), strict=True):
            ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=14)
        for i in range(len(controllers)):
            for j in range(len(disturbances)):
                if np.isfinite(M[i, j]):
                    ax.text(
                        j,
                        i,
                        cell_label(10 ** M[i, j]),
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="white" if M[i, j] < 0.5 else "black",
                    )
        ax.set_xticks(range(len(disturbances)), disturbances, rotation=60, ha="right", fontsize=8)
        first = ax is axes[0][0]
        ax.set_yticks(
            range(len(controllers)), controllers if first else [""] * len(controllers), fontsize=8
        )
        ax.set_title(f"team: {team}")
    fig.colorbar(im, ax=axes[0].tolist(), label="log10 RMS position error during [mm]")
    out = savefig_atomic(fig, path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def _numbers(row: dict[str, str], window: str) -> bool:
    try:
        float(row[f"rms_pos_{window}_m"]), float(row[f"rms_att_{window}_rad"])
    except ValueError:
        return False
    return True


def sweep_figure(
    rows: list[dict[str, str]], x_key: str, line_keys: list[str], window: str, path: str | Path
) -> Path:
    """RMS position and attitude error in ``window`` against the numeric field ``x_key``, one
    line per combination of ``line_keys``; diverged runs drawn as red crosses on the x axis."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    groups: dict[tuple[str, ...], list[dict[str, str]]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in line_keys), []).append(r)
    for label, rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: float(r[x_key]))
        ok = [r for r in rs if r["diverged"] != "True" and _numbers(r, window)]
        bad = [float(r[x_key]) for r in rs if r["diverged"] == "True"]
        name = ", ".join(f"{k}={v}" for k, v in zip(line_keys, label, strict=True)) or None
        for ax, col, scale in (
            (axes[0], f"rms_pos_{window}_m", 1e3),
            (axes[1], f"rms_att_{window}_rad", 1e3),
        ):
            ax.plot(
                [float(r[x_key]) for r in ok], [scale * float(r[col]) for r in ok], "o-", label=name
            )
            if bad:
                ax.plot(bad, [0.0] * len(bad), "x", color="red", ms=9, clip_on=False)
    for ax, what in zip(
        axes, ("RMS position error [mm]", "RMS attitude error [mrad]"), strict=True
    ):
        ax.set_xlabel(x_key)
        ax.set_ylabel(f"{what}, window '{window}'")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(True, alpha=0.3)
    if line_keys:
        axes[0].legend(fontsize=7)
    fig.suptitle("sweep (red x: diverged, not scored)", fontsize=10)
    out = savefig_atomic(fig, path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def campaign_figures(
    rows: list[dict[str, Any]], controllers: list[str], bound_m: float, out: str | Path
) -> dict[str, Path]:
    """A campaign's figures from its rows: the ECDF of the RMS load position error per
    controller (diverged runs at +inf), and the error against the fault level per fault kind."""
    out = Path(out)
    paths: dict[str, Path] = {}
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for c in controllers:
        e = np.sort([r["rms_pos_m"] * 1e3 if r["rms_pos_m"] is not None else np.inf
                     for r in rows if r["controller"] == c])  # fmt: skip
        if len(e):
            y = np.arange(1, len(e) + 1) / len(e)
            finite = np.isfinite(e)
            ax.step(e[finite], y[finite], where="post", label=c)
    ax.axvline(bound_m * 1e3, color="k", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_xlabel("RMS load position error from the onset [mm]")
    ax.set_ylabel("share of runs")
    ax.set_title("ECDF per controller (dashed: the success bound)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    paths["ecdf.png"] = savefig_atomic(fig, out / "ecdf.png", dpi=110)
    plt.close(fig)
    kinds = sorted({r["kind"] for r in rows})
    fig, axes = plt.subplots(1, len(kinds), figsize=(4 * len(kinds), 3.6), squeeze=False)
    for ax, k in zip(axes[0], kinds, strict=True):
        for c in controllers:
            sel = [r for r in rows if r["controller"] == c and r["kind"] == k]
            lv = [r["level"] for r in sel]
            err = [r["rms_pos_m"] * 1e3 if r["rms_pos_m"] is not None else np.nan for r in sel]
            ax.scatter(lv, err, s=8, label=c)
        ax.set_yscale("log")
        ax.set_title(k)
        ax.set_xlabel("level (fraction of the undisturbed demand)")
    axes[0][0].set_ylabel("RMS position error [mm]")
    axes[0][-1].legend(fontsize=6)
    fig.tight_layout()
    paths["error_vs_level.png"] = savefig_atomic(fig, out / "error_vs_level.png", dpi=110)
    plt.close(fig)
    return paths


def tune_figure(values: list[tuple[int, float]], path: str | Path) -> Path:
    """A study's history: each completed trial's objective and the best so far."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    if values:
        n, v = zip(*values, strict=True)
        ax.scatter(n, np.array(v) * 1e3, s=10, label="trial")
        ax.step(n, np.minimum.accumulate(np.array(v)) * 1e3, where="post", color="k", label="best")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
    ax.set_xlabel("trial")
    ax.set_ylabel("worst window's RMS position error [mm]")
    fig.tight_layout()
    out = savefig_atomic(fig, path, dpi=110)
    plt.close(fig)
    return out
