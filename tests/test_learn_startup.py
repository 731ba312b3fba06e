"""What ``pathplan learn --no-plots`` loads: no plotting library (its import is start-up time of every run)."""

from __future__ import annotations

import subprocess
import sys

from runs_helpers import SMALL

PROBE = """
import sys
from pathplan_cli.cli.app import main
sys.argv = ["pathplan", "learn", sys.argv[1], "-n", "50", "--out", sys.argv[2], "-q", "--no-plots"]
try:
    main()
except SystemExit as stop:
    assert not stop.code, stop.code
print(sorted(m for m in sys.modules if m.split(".")[0] == "matplotlib")[:3])
"""


def test_learn_without_plots_does_not_import_matplotlib(tmp_path):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(world), str(out)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]", proc.stdout
    assert (out / "weights.json").is_file()  # the run itself happened
