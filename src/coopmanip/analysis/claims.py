"""The claims of the paper's Section IV (theory §8, last bullet) as measured comparisons.

Each claim is computed from metrics.json files (never written by hand): an id, the statement
with the threshold that operationalises it, the numbers compared, and whether it holds. A run
that diverged makes every claim that needs it fail, with the reason in ``values``.
"""

from __future__ import annotations

from typing import Any

# The paper's words, made measurable. Amplitudes: 0.05 m and 0.1 rad (the scenario's).
# "tracks well" is the paper's word for the undisturbed part of the run (the saturation has its
# own claims): measured on the window before the saturation, [0, 4) s.
TRACKS_WELL_POS_M = 0.005  # RMS load position error below 10 % of the 0.05 m amplitude
TRACKS_WELL_ATT_RAD = 0.01  # RMS attitude error below 10 % of the 0.1 rad amplitude
LIMITED_FACTOR = 3.0  # "limited oscillation": RMS during <= 3 x RMS before
NOMINAL_TOL = 1.10  # "keeps the nominal behaviour": within 10 % of base before/after
OSCILLATES_FACTOR = 2.0  # "oscillates from the saturation": RMS during >= 2 x RMS before


def _w(m: dict[str, Any] | None, window: str, key: str) -> float | None:
    if m is None or m.get("diverged") or window not in m.get("windows", {}):
        return None
    return m["windows"][window][key]


def _claim(cid: str, statement: str, values: dict[str, Any], test: Any) -> dict[str, Any]:
    if any(v is None for v in values.values()):
        missing = [k for k, v in values.items() if v is None]
        return {
            "id": cid,
            "statement": statement,
            "values": {**values, "missing": missing},
            "holds": False,
        }
    return {"id": cid, "statement": statement, "values": values, "holds": bool(test(values))}


def evaluate_claims(runs: dict[str, dict[str, Any] | None]) -> list[dict[str, Any]]:
    """``runs`` maps "a-base", "a-adaptive", "b-base", "b-adaptive" (saturated runs) to their
    metrics (None if missing)."""
    ab, aa, bb, ba = (runs.get(k) for k in ("a-base", "a-adaptive", "b-base", "b-adaptive"))
    P, A = "rms_pos_error_m", "rms_att_error_rad"
    c = []
    c.append(
        _claim(
            "A-base-tracks",
            f"Case A base tracks well: before the saturation [0, 4) s, RMS load position error < "
            f"{TRACKS_WELL_POS_M} m and RMS attitude error < {TRACKS_WELL_ATT_RAD} rad",
            {"rms_pos_before": _w(ab, "before", P), "rms_att_before": _w(ab, "before", A)},
            lambda v: (
                v["rms_pos_before"] < TRACKS_WELL_POS_M
                and v["rms_att_before"] < TRACKS_WELL_ATT_RAD
            ),
        )
    )
    c.append(
        _claim(
            "A-base-limited-oscillation",
            f"Case A base suffers only limited oscillation during the saturation: RMS position and "
            f"attitude errors during [4, 7) s at most {LIMITED_FACTOR} x those before [0, 4) s",
            {
                "rms_pos_during": _w(ab, "during", P),
                "rms_pos_before": _w(ab, "before", P),
                "rms_att_during": _w(ab, "during", A),
                "rms_att_before": _w(ab, "before", A),
            },
            lambda v: (
                v["rms_pos_during"] <= LIMITED_FACTOR * v["rms_pos_before"]
                and v["rms_att_during"] <= LIMITED_FACTOR * v["rms_att_before"]
            ),
        )
    )
    c.append(
        _claim(
            "A-adaptive-reduces-oscillation",
            "Case A adaptive reduces the oscillation of the load pose during the saturation: RMS "
            "position and attitude errors during [4, 7) s below case A base's",
            {
                "adaptive_pos_during": _w(aa, "during", P),
                "base_pos_during": _w(ab, "during", P),
                "adaptive_att_during": _w(aa, "during", A),
                "base_att_during": _w(ab, "during", A),
            },
            lambda v: (
                v["adaptive_pos_during"] < v["base_pos_during"]
                and v["adaptive_att_during"] < v["base_att_during"]
            ),
        )
    )
    c.append(
        _claim(
            "A-adaptive-keeps-nominal",
            f"Case A adaptive keeps the nominal behaviour before and after the saturation: RMS "
            f"errors before [0, 4) s and late [7, 10] s within {NOMINAL_TOL} x case A base's",
            {
                "adaptive_pos_before": _w(aa, "before", P),
                "base_pos_before": _w(ab, "before", P),
                "adaptive_att_before": _w(aa, "before", A),
                "base_att_before": _w(ab, "before", A),
                "adaptive_pos_late": _w(aa, "late", P),
                "base_pos_late": _w(ab, "late", P),
                "adaptive_att_late": _w(aa, "late", A),
                "base_att_late": _w(ab, "late", A),
            },
            lambda v: all(
                v[f"adaptive_{q}_{w}"] <= NOMINAL_TOL * v[f"base_{q}_{w}"]
                for q in ("pos", "att")
                for w in ("before", "late")
            ),
        )
    )
    c.append(
        _claim(
            "B-base-tracks-position",
            f"Case B base tracks the load position: before the saturation [0, 4) s, RMS position "
            f"error < {TRACKS_WELL_POS_M} m",
            {"rms_pos_before": _w(bb, "before", P)},
            lambda v: v["rms_pos_before"] < TRACKS_WELL_POS_M,
        )
    )
    c.append(
        _claim(
            "B-base-attitude-oscillates",
            f"Case B base's attitude oscillates from the start of the saturation: RMS attitude "
            f"error during [4, 7) s at least {OSCILLATES_FACTOR} x before [0, 4) s",
            {"rms_att_during": _w(bb, "during", A), "rms_att_before": _w(bb, "before", A)},
            lambda v: v["rms_att_during"] >= OSCILLATES_FACTOR * v["rms_att_before"],
        )
    )
    c.append(
        _claim(
            "B-adaptive-mitigates",
            "Case B adaptive mitigates the attitude oscillation: RMS attitude error during "
            "[4, 7) s below case B base's",
            {"adaptive_att_during": _w(ba, "during", A), "base_att_during": _w(bb, "during", A)},
            lambda v: v["adaptive_att_during"] < v["base_att_during"],
        )
    )
    c.append(
        _claim(
            "B-adaptive-not-nominal",
            "Case B adaptive does not reach its pre-disturbance behaviour (RMS attitude error "
            "during [4, 7) s above before [0, 4) s) nor case A's tracking (above case A "
            "adaptive's during)",
            {
                "att_during": _w(ba, "during", A),
                "att_before": _w(ba, "before", A),
                "a_adaptive_att_during": _w(aa, "during", A),
            },
            lambda v: (
                v["att_during"] > v["att_before"] and v["att_during"] > v["a_adaptive_att_during"]
            ),
        )
    )
    return c
