"""``harvest-bt run --record FILE.gif|.mp4``: a video of the episode, rendered off-screen as it runs.

A ``Recorder`` is a tick observer of the runtime (``Runtime(..., observers=[recorder])``): after
every k-th tick it renders the world from the chosen viewpoint (``harvest_bt.sim.render``: the
third-person ``view``, ``side`` or ``top``, or one of the robot's cameras) and appends the frame,
stamped with the simulated time, to the file. k = max(1, round(tick_hz / fps)), so frames fall on
the simulated clock (tick 0, k, 2k, ...) and the file plays at tick_hz / k frames per second: in
real time. Rendering only reads the world, so a recorded episode has the same physics and the same
trace as an unrecorded one.

GIF frames are kept (as 8-bit palette images) until the end and written then; MP4 (H.264 through
the ffmpeg binary that the imageio-ffmpeg package ships) is streamed to the file as it goes, so it
is the one for long episodes.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np

from harvest_bt.errors import ConfigError, DependencyMissing, Location, Problem

FORMATS = (".gif", ".mp4")
DEFAULT_CAMERA = "view"
DEFAULT_FPS = 10.0
WHERE = Location("--record")


def frame_interval(tick_hz: float, fps: float) -> int:
    """Ticks between two frames for a wanted frame rate: k = max(1, round(tick_hz / fps))."""
    return max(1, round(tick_hz / fps))


def check_options(path: str, camera: str, fps: float, profile: Any) -> None:
    """Raise ConfigError (every problem) if ``--record PATH --record-camera CAMERA --record-fps FPS``
    cannot work with this robot profile; nothing is built or written."""
    problems = []
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        problems.append(Problem(WHERE, f"'{path}': the file must end in {' or '.join(FORMATS)}"))
    elif suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise DependencyMissing(WHERE, "--record FILE.mp4", "imageio-ffmpeg")
    folder = Path(path).parent
    if not folder.is_dir():
        problems.append(Problem(WHERE, f"'{path}': there is no folder '{folder}'"))
    if not fps > 0:
        problems.append(Problem(Location("--record-fps"), f"must be positive, got {fps:g}"))
    if profile is None or not profile.simulated:
        problems.append(Problem(WHERE, "recording needs a simulated robot (a profile with 'simulation:')"))
    else:
        names = viewpoint_names(profile)
        if camera not in names:
            problems.append(Problem(Location("--record-camera"), f"no camera '{camera}' (choose {', '.join(names)})"))
    if problems:
        raise ConfigError(problems)


def viewpoint_names(profile: Any) -> list[str]:
    """The viewpoints a profile offers: the third-person ones, ``far``, and its camera capabilities."""
    from harvest_bt.sim import render

    cameras = [cap for cap, config in profile.drivers.items() if callable(getattr(config.cls, "capture", None))]
    return render.viewpoint_names(cameras)


def stamp(rgb: np.ndarray, t: float) -> np.ndarray:
    """The frame with the simulated time written in its top-left corner (white on a dark box)."""
    import cv2

    out = np.ascontiguousarray(rgb)
    scale = max(0.4, rgb.shape[0] / 480.0 * 0.6)
    origin = (8, int(10 + 22 * scale))
    text = f"t = {t:.2f} s"
    (width, height), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    cv2.rectangle(out, (origin[0] - 4, origin[1] - height - 4), (origin[0] + width + 4, origin[1] + base + 2),
                  (30, 30, 30), thickness=-1)
    cv2.putText(out, text, origin, cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return out


class GifWriter:
    """Frames to an animated GIF; one palette (from the first frame) for all, so colours do not flicker."""

    def __init__(self, path: str, fps: float) -> None:
        self.path = path
        self.duration_ms = round(1000.0 / fps)
        self.frames: list[Any] = []

    def append(self, rgb: np.ndarray) -> None:
        from PIL import Image

        image = Image.fromarray(rgb)
        if not self.frames:
            self.frames.append(image.quantize(colors=256, method=Image.Quantize.MEDIANCUT))
        else:
            self.frames.append(image.quantize(palette=self.frames[0], dither=Image.Dither.NONE))

    def close(self) -> None:
        if self.frames:
            first, *rest = self.frames
            first.save(self.path, save_all=True, append_images=rest, duration=self.duration_ms, loop=0)
            self.frames = []


class Mp4Writer:
    """Frames streamed to an H.264 MP4 (yuv420p, so every player takes it) through imageio-ffmpeg."""

    def __init__(self, path: str, fps: float) -> None:
        self.path = path
        self.fps = fps
        self._pipe: Any = None

    def append(self, rgb: np.ndarray) -> None:
        height, width = rgb.shape[0] & ~1, rgb.shape[1] & ~1  # yuv420p needs even sizes
        if self._pipe is None:
            import imageio_ffmpeg

            self._pipe = imageio_ffmpeg.write_frames(
                self.path, (width, height), fps=self.fps, codec="libx264", pix_fmt_out="yuv420p",
                macro_block_size=1, quality=7, ffmpeg_log_level="error")
            self._pipe.send(None)
        self._pipe.send(np.ascontiguousarray(rgb[:height, :width]).tobytes())

    def close(self) -> None:
        if self._pipe is not None:
            self._pipe.close()
            self._pipe = None


class Recorder:
    """The runtime's tick observer that renders every k-th tick into a GIF or MP4 file.

    Args:
        robot: the episode's simulated robot (its scene is rendered; its drivers give the cameras).
        path: the output file; its suffix chooses the format.
        camera: a viewpoint name (see ``harvest_bt.sim.render``).
        fps: the wanted frame rate; frames are taken every ``frame_interval(tick_hz, fps)`` ticks.
        tick_hz: the runtime's tick rate.
    """

    def __init__(self, robot: Any, path: str, camera: str, fps: float, tick_hz: float) -> None:
        from harvest_bt.sim.render import viewpoint

        self.scene = robot.backend.scene
        try:
            self.view = viewpoint(self.scene, camera, robot.drivers)
        except KeyError as exc:
            raise ConfigError(Problem(Location("--record-camera"), str(exc.args[0]))) from None
        self.every = frame_interval(tick_hz, fps)
        self.fps = tick_hz / self.every
        self.frames = 0
        self._writer = (Mp4Writer if path.lower().endswith(".mp4") else GifWriter)(path, self.fps)

    def on_tick(self, tick: int, t: float) -> None:
        if tick % self.every:
            return
        from harvest_bt.sim.render import render

        self._writer.append(stamp(render(self.scene.world.client, self.view), t))
        self.frames += 1

    def close(self) -> None:
        self._writer.close()
