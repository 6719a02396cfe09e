"""Render a recording headless to a PNG, as the README's pictures are made.

    python tools/screenshot.py FILE.rrd OUT.png [WIDTHxHEIGHT]

The viewer takes its screenshot after its first frames, sometimes before the recording has
loaded (outlines in the default colour, text logs saying "Loading..."); a picture with more
in it is a larger PNG, so this takes three and keeps the largest. RUST_LOG=error keeps the
viewer's notifications (software rasterizer, wgpu adapter) out of the picture.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> None:
    recording, out = sys.argv[1], Path(sys.argv[2])
    size = sys.argv[3] if len(sys.argv) > 3 else "1600x900"
    env = dict(os.environ, RUST_LOG="error")
    env.setdefault("XDG_RUNTIME_DIR", tempfile.mkdtemp())
    best, best_size = None, -1
    with tempfile.TemporaryDirectory() as folder:
        for attempt in range(3):
            shot = Path(folder) / f"shot{attempt}.png"
            subprocess.run(["rerun", "--headless", recording, "--window-size", size, "--screenshot-to", str(shot)],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, timeout=300)
            if shot.stat().st_size > best_size:
                best, best_size = shot, shot.stat().st_size
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(best, out)


if __name__ == "__main__":
    main()
