"""One contract for every executor: in process, the local pool, a local Ray and a real two-node Ray cluster.

Each is held to the same checks: a half-done sweep finished on it ends with the
weights of plain ``learn`` runs bit for bit, without touching the finished run;
a tune's candidates are scored on it as in this process;
every job is reported exactly once with its result or its error, its progress
before it; a job whose worker process is killed is run again, and one whose
worker dies every time is reported as failed, never lost (in process the worker
is the driver itself, so that check is not made there). The cluster is started
once for the module and ended after it (tests/ray_cluster.py).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import executor_jobs as jobs
import pytest
from runs_helpers import invoke, refused
from test_sweep import SPEC, weights
from test_sweep_spec import write_spec

from pathplan_cli.config import load_sweep
from pathplan_cli.runs import executors, training
from pathplan_cli.runs.executors import InProcess, LocalPool, RayExecutor, ray_available
from pathplan_cli.runs.sweep import run_sweep

KINDS = ["inprocess", "pool", "ray", "cluster"]
NO_RAY = "Ray is not installed (pip install 'pathplan[ray]'; CI installs it)"


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    return write_spec(tmp_path_factory.mktemp("spec"), SPEC)


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory) -> dict[str, list[float]]:
    """Every point learned by a plain `training.create_run` + `train`, one after the other."""
    out = tmp_path_factory.mktemp("plain")
    for p in load_sweep(spec).points:
        training.train(training.create_run(p.world, p.experiment, out / p.name))
    return weights(out)


@pytest.fixture(scope="module")
def cluster():
    """The address of a two-node cluster (1 CPU each), up for this module's tests, ended after them."""
    from ray_cluster import two_nodes

    with two_nodes() as address:
        yield address


@pytest.fixture(params=KINDS)
def kind(request):
    if request.param in ("ray", "cluster"):
        if not ray_available():
            pytest.skip(NO_RAY)
        import ray

        ray.cloudpickle.register_pickle_by_value(jobs)  # Ray's workers do not have tests/ on their path
        if request.param == "cluster":
            request.getfixturevalue("cluster")
    return request.param


def executor(kind: str, request) -> executors.Executor:
    if kind == "cluster":
        return RayExecutor(address=request.getfixturevalue("cluster"))
    return executors.make(kind, 1 if kind == "inprocess" else 2)


def half_done(spec: Path, out: Path) -> Path:
    """The sweep stopped in its second run: the first done, the second at its checkpoint 2000 of 3000."""
    seen = []
    run_sweep(load_sweep(spec), out, InProcess(), on_progress=seen.append, should_stop=lambda: bool(seen) and seen[-1].episodes >= 5000, plots=False)  # fmt: skip
    first = out / load_sweep(spec).points[0].name / "log-0000.mcap"
    assert (first.parent / "before.json").is_file() and not (
        out / load_sweep(spec).points[1].name / "before.json"
    ).exists()
    return first


def sweep_on(kind: str, spec: Path, out: Path, request) -> None:
    """`pathplan sweep SPEC --executor ...`: in this process, or for the cluster as its own process."""
    if kind == "cluster":
        address = request.getfixturevalue("cluster")
        cmd = [sys.executable, "-m", "pathplan_cli", "sweep", str(spec), "--out", str(out), "--executor", "ray",
               "--address", address, "-q", "--no-plots"]  # fmt: skip
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout + res.stderr
    else:
        res = invoke("sweep", spec, "--out", out, "--executor", kind, "--workers", 1 if kind == "inprocess" else 2,
                     "-q", "--no-plots")  # fmt: skip
        assert res.exit_code == 0, res.output


def test_a_half_done_sweep_finishes_with_the_weights_of_plain_runs(kind, spec, reference, tmp_path, request):
    out = tmp_path / "out"
    first = half_done(spec, out)
    stamp = first.stat().st_mtime_ns
    sweep_on(kind, spec, out, request)
    assert weights(out) == reference  # bit for bit: the floats compared exactly, the resumed run too
    assert first.stat().st_mtime_ns == stamp  # the finished run was skipped
    rows = (out / "summary.csv").read_text().splitlines()[1:]
    assert len(rows) == 4 and all(",done," in r for r in rows)


def test_every_job_is_reported_once_and_a_killed_worker_is_run_again(kind, request, tmp_path):
    done, progress = {}, []

    def on_done(i, result, error):
        assert i not in done, f"job {i} reported twice"
        done[i] = (result, error)

    with executor(kind, request) as ex:  # one session: the pool's processes, Ray's workers kept throughout
        ex.run(jobs.echo, [1, 2, "boom", 4], lambda *a: progress.append(a), on_done)
        assert [done[i][0] for i in (0, 1, 3)] == [10, 20, 40] and done[2][0] is None
        assert "ValueError: boom" in done[2][1]  # Ray wraps it in a RayTaskError
        assert all(done[i][1] is None for i in (0, 1, 3))
        assert {(i, 2, 2) for i in (0, 1, 3)} <= set(progress) and (2, 1, 2) in progress  # progress before the end
        if kind == "inprocess":
            return  # in process, the only worker is the driver: a killed worker is a killed command
        got = {}
        ex.run(jobs.die_once, [str(tmp_path / "died")], lambda *a: None, lambda i, r, e: got.update(once=(r, e)))
        ex.run(jobs.die, [0], lambda *a: None, lambda i, r, e: got.update(always=(r, e)))
        ex.run(jobs.echo, [5], lambda *a: None, lambda i, r, e: got.update(after=(r, e)))
    assert (tmp_path / "died").exists()  # it did die once ...
    assert got["once"] == (7, None)  # ... and was run again
    result, error = got["always"]
    assert result is None and error, error  # reported, with why
    assert got["after"] == (50, None)  # the executor still works after it


def test_a_tune_scores_its_candidates_as_this_process_does(kind, request, tmp_path):
    from pathplan_cli import config
    from pathplan_cli.runs import tune as tn

    world = config.load_world(write_spec(tmp_path, SPEC).parent / "worlds" / "a.yaml")
    e = config.load_experiment("paper")
    spec = tn.Spec("random", 200, 1, n=25, holdout=50)  # 8 candidates: one batch, scored in parallel
    here = tn.tune([world], e, spec, tmp_path / "here", plots=False)
    there = tn.tune([world], e, spec, tmp_path / "there", executor(kind, request), plots=False)
    assert there.weights == here.weights and there.used == there.simulated == here.used == 200
    assert (tmp_path / "here/trace.csv").read_bytes() == (tmp_path / "there/trace.csv").read_bytes()


@pytest.mark.skipif(not ray_available(), reason=NO_RAY)
def test_the_cluster_has_two_nodes_and_runs_jobs_on_both(cluster):
    import ray

    ray.cloudpickle.register_pickle_by_value(jobs)
    got = {}
    with RayExecutor(address=cluster) as ex:
        ex.run(jobs.where, [2.0, 2.0], lambda *a: None, lambda i, r, e: got.update({i: r or e}))
        assert sum(n["Alive"] for n in ray.nodes()) == 2  # the session, joined on first use, is the cluster's
    assert len({node for node, _ in got.values()}) == 2, got  # 1 CPU each: two jobs at once, one on each


# ---------------------------------------------------------------- the factory and the sessions
def test_each_executor_has_its_own_name_and_the_factory_maps_the_flags():
    assert executors.make("local", 1).name == "inprocess"
    assert executors.make("local", 3).name == executors.make("pool", 3).name == "pool"
    assert executors.make("local", 3).workers == 3
    assert executors.make("inprocess").name == "inprocess"
    if ray_available():
        assert executors.make("ray", 2).name == "ray"


@pytest.mark.parametrize(
    "args, words",
    [
        (["--executor", "bogus"], ["--executor", "bogus", "local", "inprocess", "pool", "ray"]),
        (["--executor", "inprocess", "--workers", "2"], ["--workers 2", "inprocess", "one job at a time"]),
        (["--executor", "pool", "--address", "127.0.0.1:1"], ["--address needs --executor ray"]),
        (["--executor", "pool", "--workers", "0"], ["--workers", "at least 1"]),
    ],
)
def test_bad_executor_flags_are_exit_2_naming_them(spec, tmp_path, args, words):
    refused(invoke("sweep", spec, "--out", tmp_path / "o", "-q", *args), *words)
    refused(invoke("tune", "--method", "random", "--budget", 100, "-n", 10, "-o", tmp_path / "t", "-q", *args), *words)
    assert not (tmp_path / "o").exists() and not (tmp_path / "t").exists()


def test_a_pool_keeps_its_workers_for_a_with_block():
    got: list[dict] = [{}, {}]
    with LocalPool(2) as ex:
        for k in range(2):
            ex.run(jobs.where, [0.2] * 4, lambda *a: None, lambda i, r, e, k=k: got[k].update({i: r[1]}))
    assert set(got[1].values()) <= set(got[0].values())  # the same processes ran the second batch


@pytest.mark.skipif(not ray_available(), reason=NO_RAY)
def test_a_ray_executor_owns_one_session_for_a_with_block(monkeypatch):
    """Its own local Ray, even where RAY_ADDRESS names another (here: nothing listens there)."""
    import ray
    from ray_cluster import free_port

    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{free_port()}")
    assert not ray.is_initialized()
    with RayExecutor(2) as ex:
        for _ in range(2):
            ex.run(jobs.echo, [1], lambda *a: None, lambda *a: None)
            assert ray.is_initialized()  # kept between runs
        node = ray.get_runtime_context().get_node_id()
        ex.run(jobs.echo, [1], lambda *a: None, lambda *a: None)
        assert ray.get_runtime_context().get_node_id() == node  # the same session
    assert not ray.is_initialized()  # ended with the block
    RayExecutor(2).run(jobs.echo, [1], lambda *a: None, lambda *a: None)  # outside a block: its own session
    assert not ray.is_initialized()
