"""Teams through the command line: plan --json, evaluate, learn with its log, replay."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml
from runs_helpers import invoke

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.core.team import TeamScene
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.runlog import read_log
from pathplan_cli.runlog.decode import message_to_dict, parse
from pathplan_cli.runlog.schema import encode_batch

ROOT = Path(__file__).resolve().parents[1]
SWAP, CROSS = ROOT / "worlds" / "teams" / "team_swap.yaml", ROOT / "worlds" / "teams" / "team_crossing.yaml"
TEAM = ROOT / "experiments" / "team.yaml"


def test_plan_json_gives_one_trajectory_per_robot():
    res = invoke("plan", CROSS, "-e", TEAM, "--json", "--seed", "2")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert [r["name"] for r in doc["robots"]] == ["east", "west", "north", "south"]
    assert doc["terms"] == ["goal", "smth", "clsn", "rep"]
    for r in doc["robots"]:
        assert {"trajectory", "velocities", "arrived", "arrival_time", "collision_steps", "R"} <= set(r)
        assert len(r["trajectory"]) == len(r["velocities"]) + 1
    # the team summary agrees with its robots
    assert doc["arrived"] == all(r["arrived"] for r in doc["robots"])
    assert doc["R"] == np.mean([r["R"] for r in doc["robots"]])
    for c in doc["collision_pairs"]:
        a, b = (next(r for r in doc["robots"] if r["name"] == n) for n in c["robots"])
        assert c["step"] in a["collision_steps"] or a["min_clearance"] == 0.0
        assert a["min_clearance"] == 0.0 and b["min_clearance"] == 0.0  # a robot collision zeroes both clearances
    assert doc["min_inter_robot_distance"] > 0


def test_plan_deterministic_swap_and_its_figure(tmp_path):
    res = invoke("plan", SWAP, "-e", TEAM, "-d", "--plot", tmp_path / "swap.png")
    assert res.exit_code == 0, res.output
    assert "robot east" in res.output and "robot west" in res.output
    assert (tmp_path / "swap.png").stat().st_size > 10_000


def test_evaluate_reports_the_multi_robot_metrics():
    res = invoke("evaluate", SWAP, "-e", TEAM, "-n", "50", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)["stochastic"]
    for key in ("success_rate", "robot_robot_collision_rate", "robot_obstacle_collision_rate", "makespan",
                "sum_of_arrival_times", "min_inter_robot_distance"):  # fmt: skip
        assert key in doc
    assert doc["success_rate"] <= 1 - doc["robot_robot_collision_rate"]


def test_the_log_holds_every_robots_path(tmp_path):
    exp = load_experiment(TEAM)
    team = TeamScene.build(load_world(CROSS), exp)
    rows = []
    run(team, exp, LearnerState.start(exp), 30, runner=make_runner(team), chunk=30,
        on_chunk=lambda batch, _s: rows.append(batch.copy()))  # fmt: skip
    batch = rows[0]
    assert batch.pair_collided[: batch.n].any()  # some messages carry collision pairs
    for i, data in enumerate(encode_batch(batch, list(team.term_names), list(team.names))):
        d = message_to_dict(parse(data))
        assert [r["name"] for r in d["robots"]] == list(team.names)
        for r, rob in enumerate(d["robots"]):
            k = batch.robot_steps[i, r]
            assert np.array_equal(rob["trajectory"], batch.robot_positions[i, r, : k + 1])
            assert rob["R"] == batch.robot_R[i, r]
        assert len(d["collision_pairs"]) == int(batch.pair_collided[i].sum())
        assert d["interaction_b_after"][0] == batch.b_after[i, 3]
        assert d["R"] == batch.R[i]


def test_learn_a_team_logs_plots_and_replays(tmp_path):
    out = tmp_path / "run"
    res = invoke("learn", SWAP, "-e", TEAM, "--episodes", 1500, "--out", out, "--quiet")
    assert res.exit_code == 0, res.output
    final = json.loads((out / "weights.json").read_text())["final"]
    assert len(final) == 4
    log = read_log(out)
    assert len(log) == 1500
    last = log.episode(1499)
    assert len(last["robots"]) == 2 and last["interaction_b_after"][0] == final[3]
    assert (out / "fig6_path_learned.png").exists()
    res = invoke("evaluate", "--from", out, "-n", "20", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["learned"]["weights"] == final
    res = invoke("learn", "--resume", out, "--episodes", 2000, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    assert len(read_log(out)) == 2000


def test_the_environment_refuses_a_team_naming_it():
    """The environment plans one robot: a team is refused (exit 2), not
    silently planned as its first robot; a robots: list of one is the classic world and passes."""
    from pathplan_cli.core.team import one_robot
    from pathplan_cli.env.plan import PlanEnv
    from pathplan_cli.errors import PathplanError

    try:
        PlanEnv(SWAP, TEAM)
        raise AssertionError("the environment accepted a team")
    except PathplanError as err:
        assert "team_swap" in str(err) and "2 robots" in str(err)
    one = load_world(SWAP).model_copy(update={"robots": load_world(SWAP).robots[:1]})
    one_robot(one, load_experiment(ROOT / "experiments" / "paper.yaml"), "the environment")  # passes


def test_bench_times_a_team_on_the_episodes_learn_logs(tmp_path):
    """bench on a team: the loop times the first episodes of `learn` (every robot planning), so its
    step counts are those the learn run's log holds, and its per robot-candidate-step figure is the
    loop's rate over every robot's steps."""
    res = invoke("bench", SWAP, "-e", TEAM, "-n", 200, "-r", 2, "--pipeline", 200, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    loop, full = doc["loop"], doc["pipeline"]
    assert loop["runner_note"] is None  # the compiled team loop, not the NumPy reference
    assert loop["robots"] == 2 and loop["K"] == len(TeamScene.build(load_world(SWAP), load_experiment(TEAM)).candidates)
    run = tmp_path / "run"
    assert invoke("learn", SWAP, "-e", TEAM, "-n", 200, "--out", run, "-q", "--no-plots").exit_code == 0
    log = read_log(run)
    robot_steps = sum(len(r["trajectory"]) - 1 for k in range(200) for r in log.episode(k)["robots"])
    assert robot_steps > loop["steps"]  # both robots move
    assert loop["steps"] == int(log.steps.sum()) == full["log_steps"]
    assert loop["robot_steps"] == robot_steps
    assert loop["mean_robot_steps"] == robot_steps / 200
    assert full["episodes"] == full["log_episodes"] == 200
    ns = 1e9 / (loop["episodes_per_s"] * loop["mean_robot_steps"] * loop["K"])
    assert abs(loop["ns_per_candidate_step"] - ns) <= 1e-9 * ns
    assert abs(loop["us_per_step"] * 1e3 - ns * loop["K"]) <= 1e-9 * ns * loop["K"]


def _near(rgb: np.ndarray, colour, tol: float = 40.0) -> int:
    """Pixels of ``rgb`` (H, W, 3) within ``tol`` of ``colour`` (RGB in 0..1)."""
    return int((np.linalg.norm(rgb.astype(float) - np.array(colour) * 255, axis=2) < tol).sum())


def test_replay_gif_draws_each_robot_in_its_colour(tmp_path):
    from PIL import Image

    from pathplan_cli.analysis.team_plots import COLOURS

    out, gif = tmp_path / "run", tmp_path / "team.gif"
    assert invoke("learn", SWAP, "-e", TEAM, "-n", 20, "--out", out, "--quiet", "--no-plots").exit_code == 0
    ep = read_log(out).episode(19)
    res = invoke("replay", out, "--gif", gif)
    assert res.exit_code == 0, res.output
    with Image.open(gif) as im:
        n = im.n_frames
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(n - 1)
        last = np.asarray(im.convert("RGB"))
    assert n == max(len(r["trajectory"]) for r in ep["robots"])  # one frame per step of the longest robot
    blue, orange, green = COLOURS[:3]
    for colour in (blue, orange):  # robot 0 blue, robot 1 orange: marker and goal star at t = 0 ...
        assert _near(first, colour) > 30
        assert _near(last, colour) > _near(first, colour) + 100  # ... and its whole path by the last frame
    assert _near(last, green) == 0  # a third robot's colour is not used


def test_the_team_summary_says_which_team_R_the_experiment_uses(tmp_path):
    res = invoke("plan", SWAP, "-e", TEAM, "-d")
    assert res.exit_code == 0, res.output
    assert "team R (the mean of the robots' R)" in res.output and "worst" not in res.output
    doc = yaml.safe_load(TEAM.read_text())
    doc.setdefault("reward", {})["team"] = "worst"
    (tmp_path / "worst.yaml").write_text(yaml.safe_dump(doc))
    for command in ("plan", "evaluate"):
        res = invoke(command, SWAP, "-e", tmp_path / "worst.yaml", *(["-d"] if command == "plan" else ["-n", 10]))
        assert res.exit_code == 0, res.output
        assert "team R (the worst robot's R)" in res.output and "mean of the robots" not in res.output, command
