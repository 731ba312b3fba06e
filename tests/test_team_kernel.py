"""The compiled loop (pathplan_cli/fast/loop.py) on teams against the NumPy reference (learn/reinforce.py),
step for step, with learning; and a team of one against the one-robot kernel, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from runs_helpers import SMALL

from pathplan_cli.config import Experiment, World, load_experiment, load_world, parse
from pathplan_cli.core.interaction import attraction_term, repulsion_term
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene
from pathplan_cli.fast import ChunkRunner, make_runner, step
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk, run
from pathplan_cli.learn.runner import runner_for

EXACT = ("steps", "robot_steps", "robot_arrived", "robot_collided", "pair_collided", "collided", "arrived")
CLOSE = ("R", "R_time", "R_dist", "robot_R", "robot_min_clearance", "min_robot_distance", "min_clearance",
         "eligibility", "b_before", "b_after")  # fmt: skip


def both(team: TeamScene, exp: Experiment, n: int, chunk: int = 40):
    out = {}
    for name, runner in (("reference", reference_chunk), ("compiled", make_runner(team))):
        rows: list = []
        state = run(team, exp, LearnerState.start(exp), n, runner=runner, chunk=chunk,
                    on_chunk=lambda batch, _s, rows=rows: rows.append(batch.copy()))  # fmt: skip
        out[name] = (state, rows)
    return out


def assert_agree(team, exp, n, chunk=40):
    got = both(team, exp, n, chunk)
    (sa, ra), (sb, rb) = got["reference"], got["compiled"]
    for a, b in zip(ra, rb, strict=True):
        for f in EXACT:
            assert np.array_equal(getattr(a, f)[: a.n], getattr(b, f)[: b.n]), f
        for i in range(a.n):
            n = a.steps[i]  # the team's fields: robot 0's path over the whole episode
            assert np.array_equal(a.positions[i, : n + 1], b.positions[i, : n + 1])
            assert np.array_equal(a.positions[i, : n + 1], a.robot_positions[i, 0, : n + 1])
            for r in range(a.robots):
                m = a.robot_steps[i, r]
                assert np.array_equal(a.robot_positions[i, r, : m + 1], b.robot_positions[i, r, : m + 1])
                assert np.array_equal(a.robot_velocities[i, r, :m], b.robot_velocities[i, r, :m])
        for f in CLOSE:
            np.testing.assert_allclose(getattr(b, f)[: b.n], getattr(a, f)[: a.n], rtol=1e-9, atol=1e-9, err_msg=f)
    np.testing.assert_allclose(sb.b, sa.b, rtol=1e-9)
    return ra


# team_swap runs 48: its episode 41 is the first whose closest robot-robot approach is to a robot that has arrived
@pytest.mark.parametrize(("world", "n"), [("team_swap", 48), ("team_crossing", 20), ("team_circle", 20)])
def test_compiled_team_matches_the_reference_with_learning(world, n):
    exp = load_experiment("experiments/team.yaml").model_copy(deep=True)
    exp = parse(Experiment, {**exp.model_dump(mode="json"), "learning": {"epsilon": 1e-3, "seed": 3}}, "e")
    team = TeamScene.build(load_world(world), exp)
    rows = assert_agree(team, exp, n, chunk=8)  # several chunks, the last one short on 20
    assert any(r.pair_collided[: r.n].any() for r in rows)  # the comparison saw robot-robot collisions
    assert not np.array_equal(rows[-1].b_after[-1], rows[0].b_before[0])  # and learning moved b


def test_compiled_team_with_attraction_and_worst_reward_matches():
    exp = load_experiment("experiments/team_together.yaml")
    data = exp.model_dump(mode="json")
    data["reward"]["team"] = "worst"
    data["learning"] = {"epsilon": 1e-3, "seed": 1, "baseline": 50}
    exp = parse(Experiment, data, "e")
    assert_agree(TeamScene.build(load_world("team_together"), exp), exp, 60)


def one_robot_team(world: World) -> World:
    data = world.model_dump(mode="json")
    solo = {k: data.pop(k) for k in ("start", "goal", "initial_velocity", "goal_radius", "robot_radius")}
    return parse(World, {**data, "robots": [{"name": "solo", **solo}]}, "solo.yaml")


def test_a_team_of_one_in_the_compiled_loop_is_the_one_robot_kernel_bit_for_bit():
    small = parse(World, yaml.safe_load(SMALL), "small")
    exp = load_experiment("paper")
    scene, team = Scene.build(small, exp), TeamScene.build(one_robot_team(small), exp)
    rows_a, rows_b = [], []
    a = run(scene, exp, LearnerState.start(exp), 500, runner=make_runner(scene), chunk=128,
            on_chunk=lambda batch, _s: rows_a.append(batch.copy()))  # fmt: skip
    b = run(team, exp, LearnerState.start(exp), 500, runner=make_runner(team), chunk=128,
            on_chunk=lambda batch, _s: rows_b.append(batch.copy()))  # fmt: skip
    assert a.b.tobytes() == b.b.tobytes()
    for x, y in zip(rows_a, rows_b, strict=True):
        for f in ("steps", "R", "min_clearance", "eligibility", "b_after", "collided", "arrived"):
            assert getattr(x, f).tobytes() == getattr(y, f).tobytes(), f


def test_runner_for_gives_a_team_the_compiled_loop_or_says_why_not():
    exp = load_experiment("experiments/team.yaml")
    runner, note = runner_for(TeamScene.build(load_world("team_swap"), exp), exp)
    assert isinstance(runner, ChunkRunner) and note is None
    data = load_world("team_swap").model_dump(mode="json")
    data["robots"][1]["start"] = [74.3, 17]
    runner, note = runner_for(TeamScene.build(parse(World, data, "w"), exp), exp)
    assert runner is reference_chunk and "robot west" in note and "74.3" in note


def test_the_repulsion_visits_only_the_robots_within_reach_and_equals_the_reference():
    cand = make_runner(Scene.build(parse(World, yaml.safe_load(SMALL), "w"), Experiment())).candidates  # v_max 4
    cvx, cvy, v_max = cand.vx, cand.vy, cand.v_max
    K, R, L_rr, D_rr = len(cvx), 6, 3.0, 1e5
    rng = np.random.default_rng(3)
    Erep, Eatt = np.zeros(K), np.zeros(K)
    visited = []
    for _ in range(300):
        px, py = rng.integers(0, 80, R).astype(float), rng.integers(0, 80, R).astype(float)
        rho = rng.choice([0.0, 0.5, 1.0], R)
        for att in (False, True):
            inter = np.array([1.0, L_rr, D_rr, float(att), 4.0, 0.0])
            n = step.interaction(0, px[0], py[0], px, py, np.zeros(R), np.zeros(R), rho, inter, cand, Erep, Eatt)
            nxt = np.stack([px[0] + cvx, py[0] + cvy], axis=1)
            others = np.stack([px[1:], py[1:]], axis=1)
            np.testing.assert_array_equal(Erep, repulsion_term(nxt, others, rho[0] + rho[1:], L_rr, D_rr))
            if att:
                assert n == R - 1  # the attraction sums over every robot
                np.testing.assert_allclose(Eatt, attraction_term(nxt, others, 4.0), rtol=1e-13)
            else:
                # every robot a candidate reaches within L_rr is visited; none beyond v_max + L_rr + 1e-3
                dist = np.hypot(px[1:] - px[0], py[1:] - py[0])
                reach = L_rr + rho[0] + rho[1:]
                assert (dist - v_max <= reach).sum() <= n <= (dist - v_max <= reach + 1e-3).sum()
                visited.append(n)
    assert 0 < np.mean(visited) < 1  # most robots are out of reach here, so most are skipped
