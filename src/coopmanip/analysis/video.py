"""An animation of a saved run (``coopmanip video RUN_DIR``): the log's joint angles and load
poses replayed through MuJoCo's renderer, the reference pose drawn as a translucent ghost of
the load, a faulted joint marked red while its fault acts, the time and any active
disturbance written on each frame, saved as the output's suffix says: an animated GIF
(``.gif``, Pillow) or an H.264 MP4 (``.mp4``, imageio-ffmpeg's own ffmpeg); any other suffix
is refused, never silently written as another format."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError, CoopmanipError, SavedFileError
from ..io import atomic_output


def render_run(
    run_dir: str | Path,
    out_path: str | Path | None = None,
    fps: float = 20.0,
    speed: float = 1.0,
    width: int = 480,
    height: int = 360,
) -> Path:
    """Write ``run_dir/run.gif`` (or out_path, .gif or .mp4) from run_dir's log.npz and
    scenario.yaml: one frame every speed / fps seconds of simulated time. Returns the path."""
    from PIL import Image, ImageDraw

    from ..plant.render import render_states
    from ..sim.build import build
    from .runfolder import read_run

    run = Path(run_dir)
    out = Path(out_path) if out_path is not None else run / "run.gif"
    if out.suffix.lower() not in VIDEO_FORMATS:
        raise ConfigError("--out", str(out), f"a file ending in one of {sorted(VIDEO_FORMATS)}")
    log_path, sc_path = run / "log.npz", run / "scenario.yaml"
    if not (log_path.is_file() and sc_path.is_file()):
        raise CoopmanipError(f"{run} holds no log.npz and scenario.yaml (a `coopmanip run` folder)")
    for name, v, ok in (
        ("--fps", fps, 0 < fps <= 120),
        ("--speed", speed, 0 < speed <= 100),
        ("--width/--height", (width, height), 16 <= width <= 4096 and 16 <= height <= 4096),
    ):
        if not ok:
            raise ConfigError(name, v, "fps in (0, 120], speed in (0, 100], sizes 16-4096 px")
    saved = read_run(run, ("t", "q", "x_L", "x_r"), "video", scenario=True)
    log, sc = saved.log, saved.scenario
    if sc.plant.kind != "mujoco":
        raise ConfigError("plant.kind", sc.plant.kind, "mujoco (the ideal plant has no geometry)")
    t = log["t"]
    if len(t) == 0:
        raise CoopmanipError(f"{log_path} has no steps to show")
    step = max(1, int(round(speed / (fps * float(log.meta.get("control_period_s", 0.001))))))
    idx = np.arange(0, len(t), step)
    b = build(sc)
    if log["q"].shape[1] != b.team.N:
        raise SavedFileError(
            f"{log_path}: its joint positions are {log['q'].shape[1]} wide, the team of "
            f"{sc_path} has {b.team.N} joints (files of two runs)"
        )
    joints = [(d.index(b.team), d.t_start_s, d.t_end_s) for d in b.disturbances
              if hasattr(d, "index")]  # fmt: skip
    faulted = np.full(len(idx), -1)
    for j, a, e in joints:  # the faulted joint, marked while its fault acts
        faulted[(t[idx] >= a) & (t[idx] < e)] = j
    frames = render_states(
        b.plant, log["q"][idx], log["x_L"][idx], width, height, times=t[idx],
        x_ref=log["x_r"][idx], highlight=faulted,
    )  # fmt: skip
    windows = [(d.kind, d.t_start_s, d.t_end_s) for d in sc.disturbances]
    images = []
    for k, img in zip(idx, frames, strict=True):
        im = Image.fromarray(img)
        draw = ImageDraw.Draw(im)
        active = [kind for kind, a, b in windows if a <= t[k] < b]
        draw.text((8, 6), f"{sc.name}  t = {t[k]:5.2f} s", fill=(255, 255, 255))
        if active:
            draw.text((8, 20), " + ".join(active), fill=(255, 90, 90))
        images.append(im)
    with atomic_output(out) as tmp:
        if VIDEO_FORMATS[out.suffix.lower()] == "GIF":
            images[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=images[1:],
                duration=int(round(1000.0 / fps)),
                loop=0,
            )
        else:
            _write_mp4(tmp, [np.asarray(im.convert("RGB")) for im in images], fps)
    return out


#: output suffix -> format
VIDEO_FORMATS = {".gif": "GIF", ".mp4": "MP4"}


def _write_mp4(path: str, frames: list[np.ndarray], fps: float) -> None:
    """H.264 in MP4 (yuv420p, the format every player reads); odd sizes are cropped by a pixel
    (the chroma planes need even ones)."""
    import imageio_ffmpeg

    h, w = frames[0].shape[0] & ~1, frames[0].shape[1] & ~1
    writer = imageio_ffmpeg.write_frames(
        path, (w, h), fps=fps, codec="libx264", pix_fmt_out="yuv420p", macro_block_size=1,
        output_params=["-f", "mp4"],
    )  # fmt: skip
    writer.send(None)
    for f in frames:
        writer.send(np.ascontiguousarray(f[:h, :w]))
    writer.close()
