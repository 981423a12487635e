"""A video's memory does not grow with its number of frames: frames stream to the encoder.

A fresh interpreter writes a GIF and an MP4 of a length and reports its peak resident set
(``ru_maxrss``) and that of its children (the encoders; a child's peak includes the interpreter's size when it
was started, so it also says that no encoder outgrew the interpreter).  60 and 600 frames of
128x96 must peak within ``MARGIN`` of each other:

* if the frames were kept (Pillow's GIF writer did: 1.2 GB for 600 frames of 640x480, against
  0.42 GB for 60), the 540 more frames' raw RGB alone would add 540 * 128 * 96 * 3 = 19.9 MB;
* what does grow is the centroid's samples (a few numbers each: 30 KB more) and, until the
  drawn trace reaches its segment budget (2 per pixel of height, reached by the 60th frame
  here), the renderer's buffers: 1.8-2.7 MB measured (0.6 MB between repeats of one run);
* so ``MARGIN`` = 8 MB, less than half of what keeping the frames would add.  The writer this
  replaced (imageio: Pillow for GIF) grows by 31 MB here.
"""

import json
import subprocess
import sys

import pytest

MARGIN_KB = 8 * 1024

_SCRIPT = """
import json, resource, sys
from mjswim.outputs import video
from mjswim.simulate import swimmer_model
from mjswim.swimmers import load_swimmer

video.gl_backend()
folder, periods = sys.argv[1], float(sys.argv[2])
sw, orbit, _ = swimmer_model(load_swimmer("table1"), 0.7)
settings = video.VideoSettings(width=128, height=96, frames_per_period=30, text=False)
frames = [video.render_to_file(sw, periods, f"{folder}/clip{suffix}", orbit=orbit,
                               settings=settings).frames for suffix in (".gif", ".mp4")]
print(json.dumps({"frames": frames,
                  "self_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "children_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def _peak(folder, periods) -> dict:
    """Peaks of one interpreter that writes a GIF and an MP4 of ``periods`` periods."""
    folder.mkdir()
    r = subprocess.run([sys.executable, "-c", _SCRIPT, str(folder), str(periods)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.render
def test_peak_memory_does_not_grow_with_the_number_of_frames(tmp_path):
    short = _peak(tmp_path / "short", 2)      # 61 frames of each
    long = _peak(tmp_path / "long", 20)       # 601 frames of each
    assert (short["frames"], long["frames"]) == ([61, 61], [601, 601])
    assert long["self_kb"] - short["self_kb"] < MARGIN_KB, (short, long)
    assert long["children_kb"] - short["children_kb"] < MARGIN_KB, (short, long)
