"""Screenshot of a run in the real Rerun viewer, headless (Xvfb + ``rerun --screenshot-to``).

    python tools/screenshot_rerun.py [RUN] [--out docs/rerun_screenshot.png]

RUN is a run folder, an ``.mcap`` log or an ``.rrd`` recording; without it, the paper's
scenario (20 s on the circle, ideal plant, 1 kHz) is simulated and logged first. Needs
``xvfb-run`` and a Vulkan or GL driver (Debian: ``apt-get install xvfb mesa-vulkan-drivers``;
llvmpipe is enough). Rerun's analytics stay off: 0.41 has no environment switch for them
other than ``CI``, which is set for the viewer.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from nh_mj.io.rerun_view import mcap_to_rrd  # noqa: E402

WINDOW = "1400x900"  # logical points; the PNG is twice that on a scale-2 display
VIEWER_TIMEOUT_S = 180.0


def paper_run_log(path: Path) -> None:
    """Log the paper's 20 s circle scenario to ``path``, as the log tests do."""
    sys.path.insert(0, str(REPO / "tests"))
    from ideal_run_log import write_ideal_run_log

    write_ideal_run_log(path, 20.0)


def screenshot(rrd: Path, out: Path) -> None:
    """Open ``rrd`` in a viewer on a virtual display and save what it shows to ``out``."""
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    env = {**os.environ, "CI": "1", "RERUN_TELEMETRY": "0"}
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1920x1200x24", rerun, str(rrd),
                    "--window-size", WINDOW, "--screenshot-to", str(out)],
                   env=env, check=True, timeout=VIEWER_TIMEOUT_S,
                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if not out.is_file():
        raise RuntimeError(f"the viewer exited without writing {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", type=Path, help="run folder, .mcap or .rrd")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "rerun_screenshot.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "run.rrd"
        if args.run is None:
            paper_run_log(Path(tmp) / "run.mcap")
            mcap_to_rrd(Path(tmp), rrd)
        elif args.run.suffix == ".rrd":
            rrd = args.run
        else:
            mcap_to_rrd(args.run, rrd)
        screenshot(rrd, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
