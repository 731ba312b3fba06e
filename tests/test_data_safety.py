"""No output option overwrites a run's file, nor any existing file without --force;
`learn -o` refuses a directory holding another run's files; one process per run directory."""

import os
import subprocess
import sys
import time

import pytest
from runs_helpers import SMALL, invoke, make_run, refused, snapshot


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("safety"), 2000)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--export-csv", "{run}/log-0000.mcap"], ["--export-csv", "expected a .csv file"]),
        (["--export-csv", "{run}/LOG-0000.MCAP"], ["--export-csv", ".csv"]),
        (["--export-csv", "{run}/checkpoint.json", "--force"], ["--export-csv", ".csv"]),
        (["--gif", "{run}/weights.json"], ["--gif", "expected a .gif file"]),
        (["--gif", "x.json"], ["--gif", ".gif"]),
        (["--export-csv", "{run}"], ["--export-csv"]),
    ],
)
def test_replay_never_writes_onto_a_run_file(run, tmp_path, args, words):
    before = snapshot(run)
    res = invoke("replay", run, *[a.format(run=run) for a in args])
    refused(res, *words)
    assert snapshot(run) == before


def test_a_symlink_to_a_run_file_is_refused_even_with_force(run, tmp_path):
    link = tmp_path / "out.csv"
    link.symlink_to(run / "log-0000.mcap")
    before = snapshot(run)
    refused(invoke("replay", run, "--export-csv", link, "--force"), "file of a run directory")
    assert snapshot(run) == before


def test_an_existing_output_needs_force_and_is_replaced_atomically(run, tmp_path):
    csv = tmp_path / "e.csv"
    csv.write_text("keep me")
    refused(invoke("replay", run, "--export-csv", csv), "--export-csv", "--force")
    assert csv.read_text() == "keep me"
    res = invoke("replay", run, "--export-csv", csv, "--force")
    assert res.exit_code == 0, res.output
    assert csv.read_text().startswith("index,robot,steps")
    assert [p.name for p in tmp_path.iterdir()] == ["e.csv"]  # no temporary file left


def test_plan_plot_checks_suffix_and_existing(tmp_path):
    refused(invoke("plan", "--plot", tmp_path / "out.txt"), "--plot", ".png")
    png = tmp_path / "p.png"
    png.write_bytes(b"old")
    refused(invoke("plan", "--plot", png), "--force")
    assert png.read_bytes() == b"old"
    assert invoke("plan", "--plot", png, "--force").exit_code == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    from pathplan_cli.runs.outputs import write_via_tmp

    f = tmp_path / "a.csv"
    f.write_text("old")

    def boom(tmp):
        tmp.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(Exception, match="disk full while writing .*a.csv"):
        write_via_tmp(f, boom)
    assert f.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.csv"]


@pytest.mark.parametrize("name", ["log-0000.mcap", "world.yaml", "weights.json", "experiment.yaml"])
def test_learn_out_refuses_a_directory_with_another_runs_files(run, tmp_path, name):
    d = tmp_path / "d"
    d.mkdir()
    (d / name).write_bytes((run / name).read_bytes())
    (tmp_path / "w.yaml").write_text(SMALL)
    before = snapshot(d)
    refused(invoke("learn", tmp_path / "w.yaml", "-o", d, "-n", 1000, "-q"), "--out", name, "no checkpoint")
    assert snapshot(d) == before and sorted(p.name for p in d.iterdir()) == [name]


def test_learn_out_refuses_a_run_with_a_checkpoint(run, tmp_path):
    (tmp_path / "w.yaml").write_text(SMALL)
    before = snapshot(run)
    refused(invoke("learn", tmp_path / "w.yaml", "-o", run, "-n", 1000, "-q"), "already holds a run", "--resume")
    assert snapshot(run) == before


@pytest.mark.parametrize("target", ["/proc/pathplan-x", "file"])
def test_learn_out_that_cannot_be_a_directory(tmp_path, target):
    (tmp_path / "w.yaml").write_text(SMALL)
    out = tmp_path / "file" if target == "file" else target
    if target == "file":
        out.write_text("x")
    refused(invoke("learn", tmp_path / "w.yaml", "-o", out, "-n", 1000, "-q"), "--out", str(out))


def test_a_second_learn_on_a_running_directory_is_refused(tmp_path):
    world = tmp_path / "w.yaml"
    world.write_text(SMALL)
    run = tmp_path / "r"
    cmd = [
        sys.executable,
        "-m",
        "pathplan_cli",
        "learn",
        str(world),
        "-n",
        "2000000",
        "-o",
        str(run),
        "-q",
        "--no-plots",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 60
        while not list(run.glob("log-*.mcap")) and time.time() < deadline:
            time.sleep(0.2)
        assert (run / ".lock").read_text().strip() == str(proc.pid)
        text = refused(invoke("learn", "--resume", run, "-q"), f"is in use by process {proc.pid}")
        assert "Traceback" not in text
        refused(invoke("learn", world, "-o", run, "-n", 1000, "-q"))
    finally:
        proc.terminate()
        proc.wait(60)
    assert proc.returncode == 130
    assert not (run / ".lock").exists()  # released with the run


def test_the_lock_is_reentrant_and_released(tmp_path):
    from pathplan_cli.runs.lock import run_lock

    with run_lock(tmp_path), run_lock(tmp_path):
        assert (tmp_path / ".lock").read_text().strip() == str(os.getpid())
    assert not (tmp_path / ".lock").exists()


def test_tune_out_on_a_learn_run_is_refused_and_the_run_still_resumes(run, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    before = snapshot(copy)
    refused(invoke("tune", "--out", copy, "-b", 1000, "--holdout", 100, "-q", "--no-plots"), f"--out {copy}", "run")
    assert snapshot(copy) == before
    res = invoke("learn", "--resume", copy, "-n", 3000, "-q", "--no-plots")
    assert res.exit_code == 0, res.output


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    d = tmp_path_factory.mktemp("suite") / "s"
    res = invoke("worlds", "generate", "--n", 2, "--seed", 0, "--out", d, "--size", "60,60")
    assert res.exit_code == 0, res.output
    return d


def test_worlds_figure_writes_through_the_output_guard(run, suite, tmp_path):
    png = tmp_path / "f.png"
    png.write_bytes(b"mine")
    refused(invoke("worlds", "figure", suite, "--out", png), "--out", "--force")
    assert png.read_bytes() == b"mine"
    assert invoke("worlds", "figure", suite, "--out", png, "--force").exit_code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    refused(invoke("worlds", "figure", suite, "--out", tmp_path / "x.txt"), "--out", "expected a .png file")
    before = snapshot(run)
    for args in ([], ["--force"]):
        refused(invoke("worlds", "figure", suite, "--out", run / "weights.json", *args), "--out", "weights.json")
    assert snapshot(run) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]


def test_plot_replaces_a_runs_figures_only_with_force(tmp_path):
    run = make_run(tmp_path, 2000)
    assert invoke("plot", run).exit_code == 0  # none there yet: drawn
    (run / "fig4_weights.png").write_bytes(b"kept")
    before = snapshot(run)
    refused(invoke("plot", run), "fig3_reward.png", "file exists", "--force")
    assert snapshot(run) == before
    res = invoke("plot", run, "--force")
    assert res.exit_code == 0, res.output
    assert (run / "fig4_weights.png").read_bytes()[:4] == b"\x89PNG"


def test_learn_out_never_replaces_a_users_figure(tmp_path):
    (tmp_path / "w.yaml").write_text(SMALL)
    d = tmp_path / "d"
    d.mkdir()
    (d / "fig3_reward.png").write_bytes(b"mine")
    refused(invoke("learn", tmp_path / "w.yaml", "-o", d, "-n", 1000, "-q"), "--out", "fig3_reward.png", "--force")
    assert sorted(p.name for p in d.iterdir()) == ["fig3_reward.png"]
    res = invoke("learn", tmp_path / "w.yaml", "-o", d, "-n", 1000, "-q", "--no-plots")  # draws no figure
    assert res.exit_code == 0, res.output
    assert (d / "fig3_reward.png").read_bytes() == b"mine"
