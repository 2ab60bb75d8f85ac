"""The recommended controller in ten lines (the README's example): the rigid-chain adaptive law
with the sensed torque allocation on the paper's scene (joint 3 of arm 1 saturated at 4 N m in
[4, 6) s), simulated on MuJoCo.

    python examples/quickstart.py [duration_s]
"""

import sys

from coopmanip import load_scenario, run_scenario

T = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
settings = [
    "controller={kind: rigid_chain, allocation: sensed}",
    f"duration_s={T}",
    f"windows={{all: {{t0: 0, t1: {T}}}}}",
]
if T < 6.0:  # a run too short for the paper's saturation in [4, 6) s goes without it
    settings.append("disturbances=[]")
scene = load_scenario("paper", settings)
log, metrics = run_scenario(scene, out_dir=None, figure=False)
rms = metrics["windows"]["all"]
print(
    f"RMS load error: {1e3 * rms['rms_pos_error_m']:.3f} mm, "
    f"{1e3 * rms['rms_att_error_rad']:.3f} mrad"
)
