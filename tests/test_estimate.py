"""The pre-run estimate of a log's size against real runs: one robot, a team, a weight field (issue 23)."""

from __future__ import annotations

from pathlib import Path

import pytest
from runs_helpers import invoke

from pathplan_cli.cli.options import load
from pathplan_cli.runlog import log_files
from pathplan_cli.runs import training

TOLERANCE = 0.20

KINDS = {  # sizes where the old estimate was off by more than the tolerance (fig1 +26 %, team_swap -41 %)
    "fig1": (["worlds/fig1.yaml"], {}, 50_000),
    "team_swap": (["worlds/teams/team_swap.yaml", "-e", "experiments/team.yaml"], {}, 5_000),
    "field": (["worlds/fig1.yaml", "--weight-field", "4,4"], {"weight_field": "4,4"}, 20_000),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_the_log_size_estimate_is_within_20_percent_of_a_real_run(kind, tmp_path):
    args, flags, n = KINDS[kind]
    world, experiment = args[0], args[2] if "-e" in args else "experiments/paper.yaml"
    w, e = load(world, experiment, episodes=n, **flags)
    est = training.preflight(w, e, 1000, tmp_path, force=True).estimate
    out = tmp_path / "run"
    res = invoke("learn", *args, "-n", n, "--out", out, "--no-plots", "-q")
    assert res.exit_code == 0, res.output
    real = sum(f.stat().st_size for f in log_files(Path(out)))
    assert abs(est.log_bytes / real - 1) <= TOLERANCE, (kind, est.log_bytes, real)
