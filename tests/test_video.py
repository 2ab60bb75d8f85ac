"""coopmanip video: a saved run replayed through MuJoCo's offscreen renderer into a GIF."""

import numpy as np
import pytest
from PIL import Image

from coopmanip.analysis.video import render_run
from coopmanip.errors import ConfigError, CoopmanipError
from coopmanip.experiments.job import run_scenario
from coopmanip.scenario.schema import load_scenario

SHORT = [
    "duration_s=0.4",
    "windows={all: {t0: 0.0, t1: 0.4}}",
    "disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, "
    "t_start_s: 0.2, t_end_s: 0.3}]",
]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    run_scenario(load_scenario("paper", SHORT), out, figure=False)
    return out


def test_video_has_one_frame_per_interval_and_shows_the_run(run_dir):
    path = render_run(run_dir, fps=20, speed=1.0, width=96, height=72)
    assert path == run_dir / "run.gif"
    im = Image.open(path)
    assert im.n_frames == 8  # 0.4 s at 20 frames per simulated second
    frames = []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), float))
    assert frames[0].shape == (72, 96, 3)
    assert frames[0].mean() > 5  # not a black picture: the team and the floor are drawn
    assert np.abs(frames[5] - frames[0]).max() > 0  # the time (and the saturation) overlay


def test_video_rejects_bad_input(run_dir, tmp_path):
    with pytest.raises(CoopmanipError, match="no log.npz"):
        render_run(tmp_path)
    with pytest.raises(ConfigError, match="--fps"):
        render_run(run_dir, fps=0)
    ideal = tmp_path / "ideal"
    run_scenario(load_scenario("paper", [*SHORT, "plant.kind=ideal"]), ideal, figure=False)
    with pytest.raises(ConfigError, match="plant.kind"):
        render_run(ideal)


def test_the_suffix_chooses_the_format_and_nothing_else_is_written(run_dir, tmp_path):
    """--out FILE.mp4 is an H.264 MP4 (an ISO media file, frames of the asked size and count);
    another suffix is refused, not written as a GIF under that name."""
    import imageio_ffmpeg

    path = render_run(run_dir, tmp_path / "run.mp4", fps=20, speed=1.0, width=96, height=72)
    data = path.read_bytes()
    assert data[4:8] == b"ftyp"  # an ISO base media (MP4) file
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (96, 72) and meta["codec"].startswith("h264")
    frames = [np.frombuffer(f, np.uint8) for f in reader]
    assert len(frames) == 8 and frames[0].mean() > 5
    with pytest.raises(ConfigError, match="--out"):
        render_run(run_dir, tmp_path / "run.avi")
    assert not (tmp_path / "run.avi").exists()


def test_the_reference_is_a_ghost_and_the_faulted_joint_is_marked(run_dir):
    """Offset the reference by 10 cm: the ghost appears where the load is not; mark joint 3 of
    arm 1: red pixels appear that the plain frame lacks."""
    from coopmanip.plant.render import render_states
    from coopmanip.runlog import RunLog
    from coopmanip.sim.build import build

    log = RunLog.load(run_dir / "log.npz")
    plant = build(load_scenario(run_dir / "scenario.yaml")).plant
    q, x = log["q"][:1], log["x_L"][:1]
    plain = render_states(plant, q, x, 96, 72)[0].astype(int)
    ghost = render_states(plant, q, x, 96, 72, x_ref=x + [0.1, 0, 0.1, 0, 0, 0])[0].astype(int)
    marked = render_states(plant, q, x, 96, 72, highlight=np.array([2]))[0].astype(int)
    assert np.abs(ghost - plain).sum(axis=2).astype(bool).sum() > 20

    changed = np.abs(marked - plain).sum(axis=2) > 0
    assert changed.sum() > 5
    px = marked[changed]  # what the marker drew is red: red well above green and blue
    assert (px[:, 0] - np.maximum(px[:, 1], px[:, 2])).mean() > 40
