"""Team runs recorded before the one planning model replaced the team loop; it must reproduce them bit for bit.

Each case is ``pathplan learn WORLD -e EXPERIMENT --episodes 20000 --seed 0`` on copies of the
bundled team worlds and experiments (shared weights, and per-robot weights: ``weight_field:
{kind: robot}``), recorded on main at cf4c567: every final weight (every robot's row) as
``float.hex``, and a digest of the logged per-episode steps, R, clearance, weights and
eligibilities together with every robot's trajectory in every 997th episode.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.runlog import read_log

DATA = Path(__file__).parent / "data" / "golden" / "teams"

GOLDEN = {
    ("team_swap", "team"): (
        [
            "0x1.94e3e3f5e6089p+0",
            "0x1.2d9b9929a3beap+0",
            "0x1.ec6aacead5f1cp-1",
            "0x1.bd894754cbd59p-1",
        ],
        "542cea8e632a6e371be514b27d9dd5e4",
    ),
    ("team_crossing", "team"): (
        [
            "0x1.908aca1142ef3p+0",
            "0x1.1bca0afda3045p+0",
            "0x1.03b61345d72ecp+0",
            "0x1.98acee3f48cc5p-1",
        ],
        "b9e39fad784849123aac1d38b3c58623",
    ),
    ("team_together", "team_together"): (
        [
            "0x1.c0aa4d8c701fdp+0",
            "0x1.184b2d7ee9ef1p+0",
            "0x1.f5b9ef4b9f55bp-1",
            "0x1.8da0a06d6b86bp-5",
        ],
        "f893bc43e8d4235642e5d97d591bff83",
    ),
    ("team_swap", "team_perrobot"): (
        [
            "0x1.36dce7cb087d4p+0",
            "0x1.12bb654feed40p+0",
            "0x1.013f24247404cp+0",
            "0x1.f3df3c3642593p-1",
            "0x1.37c8b5be3ef5dp+0",
            "0x1.0e5203f2aa6bfp+0",
            "0x1.0269b59278435p+0",
            "0x1.f6aaa3cf6aaeep-1",
        ],
        "efe207985847c92cfc8fcb1bf685de11",
    ),
    ("team_crossing", "team_perrobot"): (
        [
            "0x1.1d5be71a54b0fp+0",
            "0x1.0a64537d8592fp+0",
            "0x1.031379b8a6776p+0",
            "0x1.ee5075f18e094p-1",
            "0x1.1d665c7bb3f8fp+0",
            "0x1.085d083046854p+0",
            "0x1.fecbaa82b17c3p-1",
            "0x1.f72bcbc48cedfp-1",
            "0x1.185225359f22bp+0",
            "0x1.fe52a41da2376p-1",
            "0x1.fae87e712c0d9p-1",
            "0x1.f6847c36058d4p-1",
            "0x1.1512ea0743bbbp+0",
            "0x1.067acd962f099p+0",
            "0x1.fdcbe50b8c51dp-1",
            "0x1.ff4d294a83dcep-1",
        ],
        "364f471216cc1154ca182d5ac4246d6d",
    ),
    ("team_together", "team_together_perrobot"): (
        [
            "0x1.648bca1d19cc9p+0",
            "0x1.0a3241ab33abbp+0",
            "0x1.fe58dedb821d2p-1",
            "0x1.c6ece7d1ac45cp-6",
            "0x1.5d6e58a9a4d86p+0",
            "0x1.0a05126c14e3dp+0",
            "0x1.fd1a4b1e71d22p-1",
            "-0x1.ffb0416276ba2p-8",
        ],
        "57df89965d14be24878a4bfe9594fc64",
    ),
}


@pytest.mark.parametrize(("world", "experiment"), sorted(GOLDEN))
def test_team_learn_reproduces_the_recorded_run(world, experiment, tmp_path):
    run = tmp_path / "run"
    args = ["learn", str(DATA / f"{world}.yaml"), "-e", str(DATA / "experiments" / f"{experiment}.yaml")]
    args += ["--episodes", "20000", "--seed", "0", "--out", str(run), "--quiet", "--no-plots"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    weights, digest = GOLDEN[world, experiment]
    saved = json.loads((run / "weights.json").read_text())
    final = np.ravel(saved["field"]["final"] if "field" in saved else saved["final"])
    assert [float(w).hex() for w in final] == weights
    log = read_log(run)
    h = hashlib.sha256()
    for a in (log.steps, log.R, log.min_clearance, log.b_after, log.eligibility):
        h.update(np.ascontiguousarray(a).tobytes())
    for k in range(0, 20000, 997):
        for robot in log.episode(k)["robots"]:
            h.update(np.asarray(robot["trajectory"], float).tobytes())
    assert len(log) == 20000 and h.hexdigest()[:32] == digest
