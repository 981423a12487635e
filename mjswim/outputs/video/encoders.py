"""Encoders: frames to an MP4 or a GIF through one ffmpeg pipe, one frame to a PNG.

Every file is written whole or not at all:

* frames stream to the encoder as they are made: each is written to ffmpeg's stdin and
  dropped, so memory does not grow with the number of frames.  Both formats go through the
  ffmpeg binary that imageio-ffmpeg ships: H.264 for MP4; for GIF a palette made for each
  frame (``palettegen=stats_mode=single`` and ``paletteuse=new=1``), which ffmpeg computes
  from that frame alone, so that it holds one frame at a time.  (Pillow, the other GIF
  writer at hand, keeps every frame until it closes the file, to merge repeated ones: 1.2 GB
  for 600 frames.)
* the file is written to a temporary name beside the output (:func:`mjswim.files.atomic_path`)
  and renamed onto it only once the encoder exited with status 0 and the file reads back with
  the right number and size of frames (:func:`probe`); any failure (ffmpeg's exit status, a
  signal such as SIGXFSZ at the file size limit, a short write, EFBIG, a file that does not
  decode) is an :class:`EncoderError` naming the cause, the temporary file is removed and the
  previous file kept.  An interrupt (SIGINT, or SIGTERM under
  :func:`mjswim.files.terminate_as_interrupt`) stops ffmpeg and removes the temporary file
  too; a temporary left by a process killed outright is removed by the next write to that
  path.  ffmpeg runs in its own session, so that a Ctrl-C reaches only this process, which
  stops it.
"""

from __future__ import annotations

import collections
import re
import signal
import subprocess
import threading
from pathlib import Path
from typing import Iterable

import numpy as np

from ...errors import ParameterError
from ...files import OutputError, atomic_path

#: What :func:`write` writes: a video by its suffix.
VIDEO_SUFFIXES = (".mp4", ".gif")
#: ffmpeg's output options by suffix.  MP4: H.264, yuv420p (what players expect), CRF 10 (the
#: quality imageio's writer used here before, quality=8).  GIF: a palette per frame (module
#: docstring), ordered dithering (stable from frame to frame where error diffusion flickers).
OUTPUT_OPTIONS = {
    ".mp4": ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "10", "-f", "mp4"],
    ".gif": ["-vf", "split[a][b];[a]palettegen=stats_mode=single[p];"
                    "[b][p]paletteuse=new=1:dither=bayer:bayer_scale=5",
             "-loop", "0", "-f", "gif"],
}
_TIMEOUT_S = 600     # reading a written file back, per file


class EncoderError(OutputError):
    """A video or picture that could not be written whole (the encoder failed or was killed,
    the disk or the file size limit ran out, or the file does not read back): nothing was
    written under its name and the previous file, if any, is kept."""


def _ffmpeg() -> str:
    import imageio_ffmpeg

    return imageio_ffmpeg.get_ffmpeg_exe()


def _reason(returncode: int, stderr: str) -> str:
    """ffmpeg's failure in words: the signal that stopped it, or its exit status and last line."""
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        if -returncode == getattr(signal, "SIGXFSZ", None):
            return f"ffmpeg was stopped by {name}: the file size limit (ulimit -f) was reached"
        return f"ffmpeg was stopped by {name}"
    last = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    return f"ffmpeg exited with status {returncode}" + (f" ({last[-1]})" if last else "")


class _Pipe:
    """One ffmpeg process encoding raw RGB frames of ``size`` (w, h) from its stdin into
    ``target`` (suffix ``suffix``) at ``fps``; its stderr drained by a thread (the last lines
    kept), so that a chatty ffmpeg never blocks."""

    def __init__(self, target: Path, suffix: str, size: tuple[int, int], fps: int):
        w, h = size
        cmd = [_ffmpeg(), "-hide_banner", "-nostats", "-loglevel", "error", "-xerror", "-y",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(fps),
               "-i", "pipe:0", "-an", *OUTPUT_OPTIONS[suffix], str(target)]
        try:
            self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, start_new_session=True)
        except OSError as err:
            raise EncoderError(f"cannot start ffmpeg ({err.strerror or err})") from None
        self._tail = collections.deque(maxlen=20)
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()

    def _drain(self) -> None:
        for line in iter(self.proc.stderr.readline, b""):
            self._tail.append(line.decode(errors="replace"))

    def send(self, img: np.ndarray) -> bool:
        """Write one frame; False if ffmpeg is gone (:meth:`close` says why)."""
        try:
            self.proc.stdin.write(np.ascontiguousarray(img).data)
            return True
        except (BrokenPipeError, ConnectionResetError):
            return False

    def close(self, target: Path) -> None:
        """End the input and wait for ffmpeg; an :class:`EncoderError` unless it exited 0."""
        try:
            self.proc.stdin.close()
        except (BrokenPipeError, ConnectionResetError):
            pass
        rc = self._reap()
        if rc != 0:
            raise EncoderError(f"cannot write {target}: {_reason(rc, ''.join(self._tail))}")

    def kill(self) -> None:
        """Stop ffmpeg now (an error or an interrupt): it must not write on after us."""
        if self.proc.poll() is None:
            self.proc.kill()
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        self._reap()

    def _reap(self) -> int:
        """Wait for ffmpeg and its stderr; its exit status."""
        rc = self.proc.wait()
        self._reader.join(timeout=10)
        self.proc.stderr.close()
        return rc


def probe(path) -> tuple[int, tuple[int, int]]:
    """(frames, (width, height)) of the video at ``path``, every frame decoded (ffmpeg's
    ``framecrc`` output: a line a frame, nothing held); an :class:`EncoderError` if it does not
    decode to the end."""
    cmd = [_ffmpeg(), "-hide_banner", "-nostdin", "-loglevel", "error", "-xerror", "-i", str(path),
           "-map", "0:v:0", "-f", "framecrc", "-"]
    try:
        proc = subprocess.run(cmd, capture_output=True, timeout=_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise EncoderError(f"cannot read back {path} ({err})") from None
    if proc.returncode != 0:
        raise EncoderError(f"{path} does not decode: {_reason(proc.returncode, proc.stderr.decode(errors='replace'))}")
    text = proc.stdout.decode(errors="replace")
    m = re.search(r"^#dimensions 0: (\d+)x(\d+)$", text, re.MULTILINE)
    count = sum(1 for ln in text.splitlines() if ln.strip() and not ln.startswith("#"))
    if m is None:
        raise EncoderError(f"{path} does not decode: no video stream")
    return count, (int(m.group(1)), int(m.group(2)))


def _checked(img, size) -> np.ndarray:
    img = np.asarray(img)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise ParameterError(f"a frame must be an (h, w, 3) uint8 array, got {img.dtype} {img.shape}")
    if size is not None and (img.shape[1], img.shape[0]) != size:
        raise ParameterError(f"frame of {img.shape[1]}x{img.shape[0]} pixels after frames of "
                             f"{size[0]}x{size[1]}: every frame of a video has one size")
    return img


def write(frames_iter: Iterable[np.ndarray], path, fps: int) -> int:
    """Write frames (h, w, 3) uint8 to ``path`` (.mp4: H.264; .gif), streaming each to ffmpeg
    as it comes; return the count.  The file appears under ``path`` only once it is complete and
    reads back with that many frames of that size (module docstring); else an
    :class:`EncoderError`, and the previous file is kept.  ``frames_iter`` is closed at the end
    (a generator's renderer is released on an error too)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ParameterError(f"{path.name}: write .mp4 or .gif (or .png for a single frame)")
    if int(fps) != fps or fps < 1:
        raise ParameterError(f"fps={fps!r} must be a positive integer")
    count, size, pipe = 0, None, None
    try:
        with atomic_path(path) as tmp:
            try:
                for img in frames_iter:
                    img = _checked(img, size)
                    if pipe is None:
                        size = (img.shape[1], img.shape[0])
                        pipe = _Pipe(tmp, suffix, size, int(fps))
                    if not pipe.send(img):
                        break          # ffmpeg is gone: close() says why
                    count += 1
                if pipe is None:
                    raise ParameterError(f"{path.name}: no frames to write")
                pipe.close(path)
            except BaseException:
                if pipe is not None:
                    pipe.kill()
                raise
            got, got_size = probe(tmp)
            if (got, got_size) != (count, size):
                raise EncoderError(f"cannot write {path}: the encoder wrote {got} frames of "
                                   f"{got_size[0]}x{got_size[1]} for {count} of {size[0]}x{size[1]}")
    finally:
        close = getattr(frames_iter, "close", None)
        if close is not None:
            close()
    return count


def write_png(img: np.ndarray, path) -> Path:
    """One frame as a PNG (Pillow, optimised), written whole or not at all: it must read back
    with the frame's size before it replaces the previous file (else an :class:`EncoderError`)."""
    from PIL import Image

    img = _checked(img, None)
    path = Path(path)
    with atomic_path(path) as tmp:
        try:
            Image.fromarray(img).save(tmp, format="PNG", optimize=True)
            with Image.open(tmp) as back:
                back.load()
                ok = back.size == (img.shape[1], img.shape[0])
        except OSError as err:
            raise EncoderError(f"cannot write {path} ({err.strerror or err})") from None
        if not ok:
            raise EncoderError(f"cannot write {path}: the PNG does not read back at "
                               f"{img.shape[1]}x{img.shape[0]}")
    return path


def decode(path) -> np.ndarray:
    """Read a video written by :func:`write` back as (n, h, w, 3) uint8, all in memory (for
    tests and short clips), through the same ffmpeg."""
    path = Path(path)
    _, (w, h) = probe(path)
    try:
        proc = subprocess.run([_ffmpeg(), "-hide_banner", "-nostdin", "-loglevel", "error", "-i",
                               str(path), "-map", "0:v:0", "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                              capture_output=True, timeout=_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise EncoderError(f"cannot read back {path} ({err})") from None
    if proc.returncode != 0:
        raise EncoderError(f"{path} does not decode: {_reason(proc.returncode, proc.stderr.decode(errors='replace'))}")
    return np.frombuffer(proc.stdout, np.uint8).reshape(-1, h, w, 3)


__all__ = ["EncoderError", "VIDEO_SUFFIXES", "write", "write_png", "decode", "probe"]
