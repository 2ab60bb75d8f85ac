"""Drive the adaptive controller from your own 1 kHz loop.

On hardware, ``measure`` reads the joint encoders and the load's pose and twist (motion
capture, or forward kinematics of a grasping arm) and ``send`` writes torques to the drives;
here a MuJoCo plant of the same team stands in for both. The controller never sees the plant:
it maps a TeamState and the time to a Command.

    python examples/controller_in_your_loop.py [seconds]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from coopmanip import (
    AdaptiveController,
    MujocoPlant,
    PlantInput,
    Sinusoid,
    TeamModel,
    paper_team,
    solve_initial_configuration,
)


def main(duration_s: float = 3.0) -> None:
    team = TeamModel(paper_team())  # two Jaco2 arms and the paper's 2.1 kg load
    q0 = solve_initial_configuration(team).q  # joint angles that put every grasp in place
    robots = MujocoPlant(team, q0)  # the stand-in for the real arms
    x0 = robots.measure().x_L
    reference = Sinusoid.create(x0, amplitude=[0.05] * 3 + [0.1] * 3, period_s=5.0)
    controller = AdaptiveController(team, "a", reference, adaptive=True)

    dt = 0.001
    compute_us, errors = [], []
    for k in range(int(round(duration_s / dt))):
        t = k * dt
        state = robots.measure()  # measure: q, dq, load pose and twist
        t0 = time.perf_counter_ns()
        command = controller.step(state, t, dt)  # law (5) + update law (6)
        compute_us.append((time.perf_counter_ns() - t0) / 1e3)
        robots.step(PlantInput(command.tau))  # send: joint torques [N m]
        errors.append(np.linalg.norm(command.terms.e_P[:3]))

    c = np.asarray(compute_us)
    print(f"{len(c)} control steps of {dt * 1e3:.0f} ms")
    print(f"controller.step: median {np.median(c):.0f} us, p99 {np.percentile(c, 99):.0f} us")
    print(f"load position error: RMS {1e3 * np.sqrt(np.mean(np.square(errors))):.2f} mm")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 3.0)
