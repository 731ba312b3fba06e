"""Position-dependent weights b_k(x, y) (Sect. 4.3): the 1 x 1 field is the global model, the per-cell
eligibility is d ln pi / d b_k(c), the kernel follows the reference, files and bad input."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from test_golden import GOLDEN, WORLDS
from typer.testing import CliRunner

from pathplan_cli import config
from pathplan_cli.cli.app import app
from pathplan_cli.config import Reward
from pathplan_cli.core.field import cell_of, start_field
from pathplan_cli.core.objective import Scene, energy
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import rollout
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk
from pathplan_cli.runlog import read_log
from pathplan_cli.runlog.field import read_fields

REPO = Path(__file__).resolve().parent.parent


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def field_exp(cells, **changes):
    e = config.with_overrides(config.load_experiment("paper"), **changes)
    return e if cells is None else config.with_overrides(e, weight_field={"cells": list(cells)})


# ------------------------------------------------------------------ the 1 x 1 field is the paper's model
@pytest.mark.parametrize("world", ["fig1", "u_trap"])
def test_1x1_field_reproduces_the_golden_global_run(world, tmp_path):
    out = tmp_path / world
    res = invoke("learn", WORLDS / f"{world}.yaml", "-n", 20000, "--seed", 0, "--weight-field", "1,1",
                 "--out", out, "--quiet", "--no-plots")  # fmt: skip
    assert res.exit_code == 0, res.output
    weights, digest = GOLDEN[world]
    doc = json.loads((out / "weights.json").read_text())
    assert [float(w).hex() for w in doc["final"]] == weights
    assert doc["field"]["cells"] == [1, 1] and [float(w).hex() for w in doc["field"]["final"][0][0]] == weights
    log = read_log(out)
    h = hashlib.sha256()
    for a in (log.steps, log.R, log.min_clearance, log.b_after, log.eligibility):
        h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest()[:32] == digest


def test_1x1_reference_matches_global_reference_bit_for_bit():
    w = config.load_world(WORLDS / "fig1.yaml")
    runs = []
    for cells in (None, (1, 1)):
        e = field_exp(cells, epsilon=1e-3)
        scene = Scene.build(w, e)
        st = LearnerState.start(e)
        buf = EpisodeBatch.empty(40, scene.max_steps)
        reference_chunk(scene, e, st, st.rng.random((40, scene.max_steps)), buf)
        runs.append((st.b.ravel().tolist(), buf.R[:40].tolist(), buf.positions[:40].tobytes()))
    assert runs[0] == runs[1]


# ------------------------------------------------------------------ the per-cell eligibility
def log_pi(scene: Scene, ep, b: np.ndarray, T: float) -> float:
    """ln pi of the recorded trajectory ``ep`` under the field ``b`` (C, 3)."""
    total, v_prev = 0.0, scene.v0
    for t in range(ep.steps):
        r, v = ep.positions[t], ep.velocities[t]
        E = scene.terms(r, v_prev)
        e_v = energy(E, b[scene.cell(r)])
        i = int(np.flatnonzero((scene.candidates == v).all(axis=1))[0])
        z = -(e_v - e_v.min()) / T
        total += z[i] - np.log(np.exp(z).sum())
        v_prev = v
    return total


def test_cell_eligibility_is_the_derivative_of_ln_pi_per_cell():
    w = config.load_world(WORLDS / "fig1.yaml")
    e = field_exp((3, 2))
    scene = Scene.build(w, e)
    T = 5.0
    rng = np.random.default_rng(3)
    b = start_field((1.0, 1.0, 1.0), scene.cells) + rng.uniform(-0.1, 0.1, (6, 3))
    ep = rollout(scene, b, T, Reward(), rng.random(scene.max_steps))
    visited = set(ep.cells.tolist())
    assert len(visited) > 1 and len(visited) < 6  # some cells visited, some not
    h = 1e-6
    for c in range(6):
        for k in range(3):
            bp, bm = b.copy(), b.copy()
            bp[c, k] += h
            bm[c, k] -= h
            fd = (log_pi(scene, ep, bp, T) - log_pi(scene, ep, bm, T)) / (2 * h)
            assert ep.cell_eligibility[c, k] == pytest.approx(fd, rel=1e-4, abs=1e-4 * max(1.0, abs(fd)))
        if c not in visited:
            assert (ep.cell_eligibility[c] == 0).all()
    assert np.allclose(ep.cell_eligibility.sum(axis=0), ep.eligibility, rtol=1e-12, atol=1e-9)


def test_cell_index_follows_x_then_y_and_clamps_outside():
    assert cell_of(0.0, 0.0, 250, 250, 4, 2) == 0
    assert cell_of(249.9, 0.0, 250, 250, 4, 2) == 3 * 2
    assert cell_of(62.5, 125.0, 250, 250, 4, 2) == 1 * 2 + 1  # a boundary belongs to the cell above
    assert cell_of(-5.0, 300.0, 250, 250, 4, 2) == 1  # outside: the nearest edge cell


# ------------------------------------------------------------------ the kernel follows the reference
def test_kernel_matches_reference_with_a_field_and_unvisited_cells_never_change():
    w = config.load_world(WORLDS / "fig1.yaml")
    e = field_exp((4, 4), epsilon=1e-3, batch=2)
    e = e.model_copy(update={"learning": e.learning.model_copy(update={"baseline": 20})})
    scene = Scene.build(w, e)
    n = 200
    out = []
    for runner in (reference_chunk, make_runner(scene)):
        st = LearnerState.start(e)
        buf = EpisodeBatch.empty(n, scene.max_steps)
        runner(scene, e, st, st.rng.random((n, scene.max_steps)), buf)
        out.append((st, buf))
    (s0, b0), (s1, b1) = out
    assert np.array_equal(b0.steps[:n], b1.steps[:n])
    assert np.array_equal(b0.positions[:n], b1.positions[:n])
    assert np.allclose(s0.b, s1.b, rtol=1e-9, atol=1e-12) and np.allclose(s0.grad, s1.grad, rtol=1e-9, atol=1e-12)
    assert np.allclose(b0.b_after[:n], b1.b_after[:n], rtol=1e-9)
    assert np.allclose(b0.eligibility[:n], b1.eligibility[:n], rtol=1e-9, atol=1e-9)
    assert np.allclose(b0.R[:n], b1.R[:n], rtol=1e-12)
    visited = {scene.cell(p) for i in range(n) for p in b0.positions[i, : b0.steps[i]]}
    unvisited = set(range(16)) - visited
    assert unvisited and visited
    for c in unvisited:  # cells the robot never stood in never change, in either loop
        assert np.array_equal(s0.b[c], [1.0, 1.0, 1.0]) and np.array_equal(s1.b[c], [1.0, 1.0, 1.0])
    assert any(not np.array_equal(s0.b[c], [1.0, 1.0, 1.0]) for c in visited)


# ------------------------------------------------------------------ files: weights.json, /field, resume
def test_kernel_matches_reference_where_the_robot_stands_beyond_the_far_edges():
    """b3 = 0: nothing keeps the robot in the arena; near the goal at the top right it stands at x >= W and
    y >= H, which the field's clamp must put in the last column and row, as the reference does."""
    from test_kernels import assert_agree, experiment, small

    world = small(start=[40, 30], goal=[58, 48], goal_radius=1.5, max_steps=30, obstacles=[])
    e = config.with_overrides(experiment(weights=(1.0, 1.0, 0.0), temperature=20.0, epsilon=1e-3),
                              weight_field={"cells": [3, 2]})  # fmt: skip
    scene = Scene.build(world, e)
    n = 24
    b0 = LearnerState.start(e).b + np.linspace(0.0, 0.5, 18).reshape(6, 3) * [1, 1, 0]  # each cell its b1, b2
    runs = []
    for runner in (reference_chunk, make_runner(scene)):
        st = LearnerState.start(e)
        st.b = b0.copy()
        st.rng = np.random.default_rng(5)
        buf = EpisodeBatch.empty(n, scene.max_steps)
        runner(scene, e, st, st.rng.random((n, scene.max_steps)), buf)
        runs.append((st, buf))
    assert_agree(*runs)  # trajectories exactly, weights to rounding
    ref = runs[0][1]
    stood = np.concatenate([ref.positions[i, : ref.steps[i]] for i in range(n)])
    assert (stood[:, 0] >= world.arena.width).any() and (stood[:, 1] >= world.arena.height).any()
    assert (ref.R[:n] > 0).any()  # and learning moved the weights
    assert not np.array_equal(runs[0][0].b, b0)


def test_field_run_files_resume_bit_for_bit_and_plots(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    common = ("--seed", 1, "--weight-field", "3,2", "--quiet", "--path-every", 0)
    assert invoke("learn", "-n", 24000, "--out", whole, "--no-plots", *common).exit_code == 0
    res = invoke("learn", "-n", 12000, "--out", part, "--no-plots", *common)
    assert res.exit_code == 0, res.output
    res = invoke("learn", "--resume", part, "-n", 24000, "--quiet")
    assert res.exit_code == 0, res.output
    a, b = (json.loads((d / "weights.json").read_text()) for d in (whole, part))
    assert a["field"] == b["field"] and a["final"] == b["final"]
    f = a["field"]
    assert f["cells"] == [3, 2] and np.shape(f["final"]) == (3, 2, 3) and np.shape(f["initial"]) == (3, 2, 3)
    assert a["final"] == f["final"][0][0]  # the start (20, 20) is in cell (0, 0)
    la, lb = read_log(whole), read_log(part)
    assert np.array_equal(la.R, lb.R) and np.array_equal(la.b_after, lb.b_after)
    ha, hb = read_fields(whole), read_fields(part)
    assert ha.episodes.tolist() == [10000, 20000, 24000] and hb.episodes.tolist() == [10000, 12000, 20000, 24000]
    assert np.array_equal(ha.b[-1].reshape(3, 2, 3), np.array(f["final"]))
    assert {p.name for p in part.glob("fig*.png")} >= {"fig7_weight_field.png", "fig8_field_cells.png"}
    # evaluate and plan use the learned field
    res = invoke("evaluate", "--from", whole, "-n", 50, "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["learned"]["field"] == f["final"]
    res = invoke("plan", "--from", whole, "-d", "--json")
    assert res.exit_code == 0, res.output
    assert read_log(whole) is not None


def test_global_run_writes_no_field(tmp_path):
    out = tmp_path / "g"
    assert invoke("learn", "-n", 2000, "--out", out, "--quiet", "--no-plots").exit_code == 0
    assert read_fields(out) is None and "field" not in json.loads((out / "weights.json").read_text())
    assert "weight_field" not in (out / "experiment.yaml").read_text()


# ------------------------------------------------------------------ bad input: exit 2
@pytest.mark.parametrize(
    "value, words",
    [("0,2", "NX"), ("2,-1", "NY"), ("65,1", "less than or equal to 64"), ("2", "two integers"), ("a,b", "two")],
)
@pytest.mark.parametrize("command", ["plan", "learn", "evaluate"])
def test_bad_weight_field_is_exit_2(command, value, words, tmp_path):
    res = invoke(command, "--weight-field", value, *(["--out", tmp_path / "r"] if command == "learn" else []))
    assert res.exit_code == 2, res.output
    assert words in res.output and "Traceback" not in res.output
    assert not (tmp_path / "r").exists()


def test_bad_weight_field_in_a_file_is_exit_2(tmp_path):
    p = tmp_path / "e.yaml"
    p.write_text("objective: {weight_field: {cells: [0, 4]}}\n")
    res = invoke("plan", "-e", p)
    assert res.exit_code == 2 and "weight_field" in res.output


def test_a_field_cannot_be_added_to_a_started_run(tmp_path):
    run = tmp_path / "g"
    assert invoke("learn", "-n", 2000, "--out", run, "--quiet", "--no-plots").exit_code == 0
    res = invoke("learn", "--resume", run, "--weight-field", "2,2", "-n", 4000)
    assert res.exit_code == 2 and "--weight-field" in res.output
    # a checkpoint whose weights do not match the experiment's layout (e.g. one edited by hand)
    ck = json.loads((run / "checkpoint.json").read_text())
    ck["b"], ck["grad"] = [ck["b"]] * 4, [ck["grad"]] * 4
    (run / "checkpoint.json").write_text(json.dumps(ck))
    res = invoke("learn", "--resume", run, "-n", 4000, "--quiet")
    assert res.exit_code == 2 and "global weights" in res.output, res.output


# ------------------------------------------------------------------ the bundled world of the experiment
def test_box_and_door_needs_opposite_trade_offs():
    """worlds/box_and_door.yaml's description: b = (1,1,1) arrives grazing the box and the door;
    a global b3 >= 1.5 clears the box but never arrives."""
    from pathplan_cli.learn.evaluate import deterministic

    w = config.load_world(REPO / "worlds" / "box_and_door.yaml")
    e = config.load_experiment("paper")
    scene = Scene.build(w, e)
    ep = deterministic(scene, e, np.array([1.0, 1.0, 1.0]))
    assert ep.arrived and ep.arrival_time == 21 and not ep.collision_steps
    seg = scene.geometry.segment_clearance(ep.positions[:-1], ep.positions[1:])
    assert seg[13] < 1.5 and seg[14] < 1.5  # t = 14, 15: the box's corner
    assert seg[17] < 0.5 and 184 <= ep.positions[18, 0] <= 204  # t = 18: the door's jamb
    for b3 in (1.5, 2.0, 3.0):
        ep = deterministic(scene, e, np.array([1.0, 1.0, b3]))
        assert not ep.arrived and ep.min_clearance > 13  # safe from the box, but kept out of the door


def test_b3_below_zero_in_any_cell_is_warned():
    from pathplan_cli.learn.health import Window, health

    e = field_exp((2, 2))
    st = LearnerState.start(e)
    assert "b3" not in health(st, Window(10))
    st.b[3, 2] = -0.5
    msg = health(st, Window(10))["b3"]
    assert "b3 = -0.5 < 0 in weight-field cell 3" in msg


def test_field_scene_has_one_cell_each_coloured_by_b3():
    from pathplan_cli.runlog.field import FieldMessage, encode, scene

    b = start_field((1.0, 1.0, 1.0), (3, 2))
    b[5, 2] = 2.0
    up = scene(b, (3, 2), 250.0, 250.0, (1.0, 1.0, 1.0), 0)
    cubes = up.entities[0].cubes
    assert len(cubes) == 6 and cubes[5].color.r > cubes[0].color.r and cubes[5].pose.position.z < 0
    m = FieldMessage.FromString(encode(7, b, (3, 2), 250.0, 250.0))
    assert (m.episode, m.nx, m.ny) == (7, 3, 2) and list(m.b3) == b[:, 2].tolist()


def test_a_field_run_says_which_cell_its_b_is_everywhere(tmp_path):
    """The bar, the summary and evaluate --from show one cell's b, the start's, and say so."""
    from runs_helpers import SMALL

    world = tmp_path / "small.yaml"
    world.write_text(SMALL)  # start (8, 20) in a 60 x 40 arena: cell (0, 2) of 4 x 4
    out = tmp_path / "r"
    res = invoke("learn", world, "-n", 3000, "--weight-field", "4,4", "--out", out, "--no-plots")
    assert res.exit_code == 0, res.output
    doc = json.loads((out / "weights.json").read_text())
    start = doc["field"]["final"][0][2]
    assert doc["final"] == start
    assert "b* below: the weights of start cell (0, 2) of 4 x 4" in res.output
    bar = next(ln for ln in res.output.splitlines() if ln.startswith("learn "))
    assert bar.endswith(" ".join(f"{x:9.3f}" for x in start)), bar
    assert "weights b, start cell (0, 2) of 4 x 4" in res.output
    res = invoke("evaluate", "--from", out, "-n", 20)
    assert res.exit_code == 0, res.output
    assert "learned: weights b of the start cell (0, 2) of 4 x 4" in res.output
    res = CliRunner().invoke(app, ["replay", str(out)], env={"COLUMNS": "200"})  # the row unwrapped
    assert res.exit_code == 0 and "b initial -> final, start cell (0, 2)" in res.output, res.output
