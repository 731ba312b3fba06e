"""ORCA's step batched over robots (``TeamWalk.move``, ``Orca.episode``): the same episodes as one robot at a time.

``tests/data/orca/episodes.npz`` holds :func:`record` of the code before the batching (every robot's
clearance one ``segment_clearance`` call, every pair one ``closest_approach``, ORCA's preferred and cut
velocities robot by robot): 1 unperturbed and 4 perturbed episodes (``default_rng(7)``) per world.
"""

from __future__ import annotations

import numpy as np
import pytest

from pathplan_cli.config import load_experiment, load_world, parse
from pathplan_cli.config.models import World
from pathplan_cli.core.team import TeamScene
from pathplan_cli.core.team_walk import TeamWalk

TEAM = load_experiment("experiments/team.yaml")
WORLDS = ("team_swap", "team_crossing", "team_circle")


def record(name: str) -> dict[str, np.ndarray]:
    """Five ORCA episodes of ``name``: every robot's positions (NaN after its end), clearance, collision
    count, the pair collisions and the team's R, R_time, R_dist and closest distance."""
    from pathplan_cli.baselines.orca import Orca

    o = Orca(load_world(name), TEAM)
    rng = np.random.default_rng(7)
    eps = [o.episode(None)] + [o.episode(rng.random(o.scene.draws)) for _ in range(4)]
    out = {}
    for k, ep in enumerate(eps):
        pad = [((0, o.scene.max_steps + 1 - len(r.positions)), (0, 0)) for r in ep.robots]
        out[f"{name}/{k}/positions"] = np.stack(
            [np.pad(r.positions, p, constant_values=np.nan) for r, p in zip(ep.robots, pad)]
        )
        out[f"{name}/{k}/clearance"] = np.array([r.min_clearance for r in ep.robots])
        out[f"{name}/{k}/collisions"] = np.array([len(r.collision_steps) for r in ep.robots])
        out[f"{name}/{k}/pairs"] = np.array(ep.pair_collisions, dtype=np.int64).reshape(-1, 3)
        out[f"{name}/{k}/scalars"] = np.array([ep.R, ep.R_time, ep.R_dist, ep.min_robot_distance])
    return out


@pytest.mark.parametrize("name", WORLDS)
def test_orca_episodes_are_those_of_the_robot_by_robot_step_bit_for_bit(name):
    pytest.importorskip("pyrvo")
    ref = np.load("tests/data/orca/episodes.npz")
    got = record(name)
    assert sorted(got) == sorted(k for k in ref.files if k.startswith(f"{name}/"))
    for key, value in got.items():
        assert np.array_equal(value, ref[key], equal_nan=True), key


def mixed() -> World:
    """Three robots of three radii among a box, a triangle and a disc, in a small arena."""
    robots = [
        {"name": f"r{i}", "start": s, "goal": g, "goal_radius": 1, "robot_radius": rho}
        for i, (s, g, rho) in enumerate((([3, 3], [27, 27], 0.5), ([27, 3], [3, 27], 1.0), ([15, 2], [15, 28], 1.7)))
    ]
    obstacles = [
        {"type": "rectangle", "min": [8, 12], "max": [12, 16]},
        {"type": "polygon", "vertices": [[18, 8], [24, 10], [20, 14]]},
        {"type": "circle", "center": [15, 22], "radius": 2},
    ]
    data = {"name": "mixed", "arena": {"width": 30, "height": 30}, "candidates": {"v_max": 3, "step": 1}}
    return parse(World, {**data, "max_steps": 40, "robots": robots, "obstacles": obstacles}, "mixed.yaml")


@pytest.mark.parametrize("world", [mixed(), load_world("team_circle")], ids=["mixed", "team_circle"])
def test_the_batched_clearance_is_each_robots_own_segment_clearance(world):
    team = TeamScene.build(world, TEAM)
    walk = TeamWalk(team)
    rng = np.random.default_rng(0)
    movers = list(range(team.size))
    for _ in range(200):  # segments anywhere, some outside the arena, some through obstacles
        a = rng.uniform(-2, world.arena.width + 2, (team.size, 2))
        b = a + rng.normal(0, 4, (team.size, 2))
        got = walk._clearances(movers, a, b)
        own = [team.robots[i].geometry.segment_clearance(a[i], b[i])[0] for i in movers]
        assert np.array_equal(got, own)
    assert len({s.geometry.robot_radius for s in team.robots}) == (3 if world.name == "mixed" else 1)


def test_the_batched_pair_check_is_closest_approach_pair_by_pair():
    from pathplan_cli.core.interaction import closest_approach
    from pathplan_cli.core.records import pairs

    team = TeamScene.build(mixed(), TEAM)
    rng = np.random.default_rng(1)
    walk = TeamWalk(team)
    touched = 0
    for _ in range(20):
        before = walk.positions
        v = {i: rng.normal(0, 3, 2) for i in walk.live}
        if not v:
            break
        gap, dmin, hits = walk.robot_gap.copy(), walk.min_distance, len(walk.pair_collisions)
        walk.move(v)
        after = walk.positions
        expect = []
        for i, j in pairs(team.size):
            if i in v or j in v:
                d = closest_approach(before[i], after[i], before[j], after[j])
                dmin = min(dmin, d)
                g = d - team.radii[i] - team.radii[j]
                gap[[i, j]] = np.minimum(gap[[i, j]], max(g, 0.0))
                if g <= 0:
                    expect.append((i, j, walk.t))
        assert walk.min_distance == dmin and np.array_equal(walk.robot_gap, gap)
        assert walk.pair_collisions[hits:] == expect
        touched += len(expect)
    assert touched, "the random steps never made two robots touch: the check of the contacts is idle"
