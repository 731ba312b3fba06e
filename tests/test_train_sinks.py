"""The run loop's parts: a run prepares its world once and hands every chunk to its sinks once."""

from __future__ import annotations

import json

import pytest
from runs_helpers import SMALL, invoke, refused, snapshot

from pathplan_cli import config
from pathplan_cli.runs import training
from pathplan_cli.runs.resume import reopen
from pathplan_cli.runs.sinks import Sink


class Recorder(Sink):
    """Every call it gets, in order; ``fail_at``: raise on that chunk (1-based)."""

    def __init__(self, fail_at: int = 0) -> None:
        self.calls: list[tuple] = []
        self.fail_at = fail_at

    def on_start(self, run) -> None:
        self.calls.append(("start", run.state.episode, run.total))

    def on_chunk(self, chunk) -> None:
        self.calls.append(("chunk", chunk.state.episode, chunk.batch.n))
        if sum(c[0] == "chunk" for c in self.calls) == self.fail_at:
            raise RuntimeError("a sink failed")

    def on_end(self, state, ok: bool) -> None:
        self.calls.append(("end", state.episode, ok))

    def on_message(self, text: str, warning: bool) -> None:
        self.calls.append(("message", text, warning))


def new_run(tmp_path, n: int, name: str = "run", **flags):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    e = config.with_overrides(config.load_experiment("paper"), episodes=n, seed=3, **flags)
    return training.create_run(config.load_world(world), e, tmp_path / name)


def test_a_sink_gets_start_every_chunk_once_and_end(tmp_path):
    rec = Recorder()
    summary = training.train(new_run(tmp_path, 3000), training.TrainOptions(path_every=0), [rec])
    kinds = [c[0] for c in rec.calls]
    assert kinds == ["message", "start", "chunk", "chunk", "chunk", "end"]  # the estimate, then one call per chunk
    assert "3,000 episodes: about" in rec.calls[0][1] and rec.calls[0][2] is False
    assert rec.calls[1] == ("start", 0, 3000)
    assert [c[1:] for c in rec.calls[2:5]] == [(1000, 1000), (2000, 1000), (3000, 1000)]
    assert rec.calls[-1] == ("end", 3000, True)
    assert summary.episodes == summary.new_episodes == 3000 and summary.finished


def test_a_failing_sink_keeps_what_the_log_holds_and_the_resume_is_exact(tmp_path):
    """Sinks after the run's own see a chunk logged and checkpointed; a resume then matches a whole run."""
    whole = new_run(tmp_path, 4000, "whole")
    training.train(whole, training.TrainOptions(checkpoint_every=10_000))
    broken = new_run(tmp_path, 4000, "broken")
    rec = Recorder(fail_at=2)
    with pytest.raises(RuntimeError, match="a sink failed"):
        training.train(broken, training.TrainOptions(checkpoint_every=10_000), [rec])
    assert rec.calls[-1] == ("end", 2000, False)
    assert json.loads((broken / "weights.json").read_text())["episodes"] == 2000
    training.train(broken)
    assert (
        json.loads((broken / "weights.json").read_text())["final"]
        == (json.loads((whole / "weights.json").read_text())["final"])
    )


def test_learn_builds_the_scene_and_its_loop_once(tmp_path, monkeypatch):
    """preflight's scene and compiled loop are the ones the run learns with (a field run too)."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn import runner

    built = {"scene": 0, "runner": 0}
    scene_build, runner_for = Scene.build.__func__, runner.runner_for

    def count_scene(cls, *a, **k):
        built["scene"] += 1
        return scene_build(cls, *a, **k)

    def count_runner(*a, **k):
        built["runner"] += 1
        return runner_for(*a, **k)

    monkeypatch.setattr(Scene, "build", classmethod(count_scene))
    monkeypatch.setattr(runner, "runner_for", count_runner)
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    res = invoke("learn", world, "-n", 2000, "--weight-field", "2,2", "--out", tmp_path / "r", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    assert built == {"scene": 1, "runner": 1}


def test_a_resume_takes_its_episodes_inside_the_experiment_and_writes_nothing_until_it_runs(tmp_path):
    run = new_run(tmp_path, 2000)
    training.train(run)
    before = snapshot(run)
    begin = reopen(run, 3000)
    assert begin.experiment.learning.episodes == 3000 and begin.changed and begin.state.episode == 2000
    assert snapshot(run) == before
    summary = training.train(run, begin=begin)
    assert summary.new_episodes == 1000 and summary.finished
    assert "episodes: 3000" in (run / "experiment.yaml").read_text()


def test_a_resume_below_the_episodes_done_is_refused_naming_the_checkpoint(tmp_path):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    out = tmp_path / "r"
    assert invoke("learn", world, "-n", 2000, "--out", out, "-q", "--no-plots").exit_code == 0
    before = snapshot(out)
    refused(invoke("learn", "--resume", out, "-n", 1000, "-q"), "checkpoint.json", "at least the episodes done")
    assert snapshot(out) == before
