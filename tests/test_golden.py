"""Results recorded before the package was restructured; a pure refactor must reproduce them bit for bit.

Each case is ``pathplan learn WORLD --episodes 20000 --seed 0`` on a copy of a bundled world,
recorded on main before the move to subpackages: the final weights (as ``float.hex``)
and a digest of the logged per-episode steps, R, clearance, weights and eligibilities.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.runlog import read_log

WORLDS = Path(__file__).parent / "data" / "golden"  # the bundled worlds as they were when recorded

GOLDEN = {
    "fig1": (
        ["0x1.18c00addfe10bp+0", "0x1.36870d7eca193p-1", "0x1.5cc46e682cbb3p+0"],
        "54701d51a511b81a68fd573286830936",
    ),
    "narrow_passage": (
        ["0x1.3d16fdb9aec22p+0", "0x1.caff7eacde611p-1", "0x1.d7991beda0ee9p-1"],
        "4f9e09f10ffcb70db59972a13f37dfbb",
    ),
    "u_trap": (
        ["0x1.17d37a357a74dp+0", "0x1.d39e6e2bdea88p-1", "0x1.29d34a6acc4b0p+0"],
        "80f45a375de1e975dfa4a83769874f54",
    ),
}


@pytest.mark.parametrize("world", sorted(GOLDEN))
def test_learn_reproduces_the_recorded_run(world, tmp_path):
    out = tmp_path / world
    args = [
        "learn",
        str(WORLDS / f"{world}.yaml"),
        "--episodes",
        "20000",
        "--seed",
        "0",
        "--out",
        str(out),
        "--quiet",
        "--no-plots",
    ]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    weights, digest = GOLDEN[world]
    final = json.loads((out / "weights.json").read_text())["final"]
    assert [float(w).hex() for w in final] == weights
    log = read_log(out)
    h = hashlib.sha256()
    for a in (log.steps, log.R, log.min_clearance, log.b_after, log.eligibility):
        h.update(np.ascontiguousarray(a).tobytes())
    assert len(log) == 20000 and h.hexdigest()[:32] == digest
