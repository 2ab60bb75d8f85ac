"""A scenario from the library, varied in code: how case A (base and adaptive) tracks as the
real payload grows beyond the controller's model (the plant's load is heavier).

    python examples/sweep_payload.py [seconds]
"""

from __future__ import annotations

import sys

from coopmanip import load_scenario, run_scenario


def main(duration_s: float = 10.0) -> None:
    print("mass scale | adaptive | RMS position [mm] | RMS attitude [mrad] | real-time factor")
    for scale in (1.0, 1.25, 1.5):
        for adaptive in (False, True):
            sc = load_scenario(
                "paper-nominal",
                [
                    f"duration_s={duration_s}",
                    f"windows={{all: {{t0: 0.0, t1: {duration_s}}}}}",
                    f"disturbances=[{{kind: payload_mismatch, mass_scale: {scale}}}]",
                    f"controller.adaptive={str(adaptive).lower()}",
                ],
            )
            _, m = run_scenario(sc)  # no folder: nothing written
            if m["diverged"]:
                print(f"{scale:10.2f} | {adaptive!s:8} | diverged at {m['diverged_at_s']:.2f} s")
                continue
            w = m["windows"]["all"]
            print(
                f"{scale:10.2f} | {adaptive!s:8} | {1e3 * w['rms_pos_error_m']:17.2f} | "
                f"{1e3 * w['rms_att_error_rad']:19.1f} | {m['realtime_factor']:.0f}"
            )


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 10.0)
