"""The suite answer from hand-built sweep and index tables whose verdicts are known."""

import csv
from pathlib import Path

import numpy as np
import pytest

from pathplan_cli.analysis.suite_report import METRICS, figure, markdown, per_world, rank_correlation

GAINS = {  # world -> per-seed (R_before, R_last)
    "suite-000": [(4.0, 8.0), (4.1, 8.2), (3.9, 7.9)],  # improves clearly: gain ~4
    "suite-001": [(5.0, 5.3), (5.0, 4.8), (5.0, 5.1)],  # within noise
    "suite-002": [(6.0, 5.0), (6.1, 5.0), (5.9, 5.1)],  # gets worse: gain ~-1
}

WALL = """
name: wall
arena: {width: 10, height: 10}
start: [1, 5]
goal: [9, 5]
goal_radius: 0
candidates: {v_max: 1, step: 1}
max_steps: 40
obstacles:
  - {type: rectangle, min: [4, 0], max: [6, 8]}
"""
"""Unit moves round a box: 4 up, 8 across, 4 down, so no episode arrives in fewer than 16 steps."""


@pytest.fixture
def tables(tmp_path):
    summary, index = tmp_path / "summary.csv", tmp_path / "index.csv"
    with open(summary, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["name", "world", "status", "episodes", "R_before", "R_last", "gain", "collision_rate", "arrival_time_last"]
        )
        for world, seeds in GAINS.items():
            for k, (a, b) in enumerate(seeds):
                w.writerow([f"seed={k}", world, "done", 100000, a, b, b - a, 0.1, 17 + k])
            (tmp_path / f"{world}.yaml").write_text(WALL.replace("wall", world))
        w.writerow(["seed=9", "suite-000", "failed", "", "", "", "", "", ""])  # a failed run is left out
    with open(index, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["file", *METRICS])
        for rank, world in enumerate(GAINS):
            w.writerow([f"{world}.yaml", rank, 0.1 * rank, 1.0 + 0.01 * rank, 10 - rank, 12 - rank])
    return summary, index


def test_per_world_means_and_verdicts(tables):
    rows = {r["world"]: r for r in per_world(*tables)}
    assert [r["seeds"] for r in rows.values()] == [3, 3, 3]
    assert rows["suite-000"]["gain"] == pytest.approx(np.mean([4.0, 4.1, 4.0]))
    assert rows["suite-000"]["improves"] and not rows["suite-001"]["improves"] and not rows["suite-002"]["improves"]
    assert rows["suite-002"]["gain"] < 0


def test_markdown_counts_and_correlation(tables, tmp_path):
    rows = per_world(*tables)
    text = markdown(rows)
    assert "**1 of 3**" in text and "it lowers it on 1" in text
    # gain falls with difficulty rank in this table: rho = -1
    assert "| difficulty_rank | -1.00 |" in text
    assert figure(rows, tmp_path / "g.png").stat().st_size > 1000


def test_rank_correlation_by_hand():
    assert rank_correlation(np.array([1, 2, 3, 4]), np.array([10, 20, 30, 40])) == pytest.approx(1.0)
    assert rank_correlation(np.array([1, 2, 3, 4]), np.array([4, 3, 2, 1])) == pytest.approx(-1.0)


def test_the_table_sets_the_arrival_time_against_the_lower_bound(tables):
    rows = per_world(*tables)
    assert [r["lower_bound"] for r in rows] == [16, 16, 16]  # the hand count of WALL
    assert rows[0]["arrival_time"] == pytest.approx(18.0)  # the mean of 17, 18, 19 over the seeds
    assert "| 0.100 | - | 18.0 | 16 |" in markdown(rows)  # untuned: no run directory to read


def test_a_bundled_worlds_row_has_its_arrival_bound_and_the_untuned_arrival_time_of_its_runs(tmp_path):
    """suite-008 of worlds/suite/: the bound is ``arrival_bound`` of its file; the untuned arrival time the
    mean over the runs' ``before.json`` (one run by its ``run_dir``, one found by its name in the sweep)."""
    import json

    from pathplan_cli.config import load_world
    from pathplan_cli.worldgen.lattice import arrival_bound

    bound = arrival_bound(load_world("worlds/suite/suite-008.yaml"))
    summary = tmp_path / "sweep" / "summary.csv"
    elsewhere = tmp_path / "moved" / "seed=0"
    for d, t in ((elsewhere, 31.0), (summary.parent / "suite-008" / "seed=1", 35.0)):
        d.mkdir(parents=True)
        (d / "before.json").write_text(json.dumps({"R": {"mean": 4.0}, "mean_arrival_time": t}))
    with open(summary, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["name", "world", "status", "R_before", "R_last", "gain", "collision_rate", "arrival_time_last", "run_dir"]
        )
        w.writerow(["suite-008/seed=0", "suite-008", "done", 4, 5, 1, 0, 24, elsewhere])
        w.writerow(["suite-008/seed=1", "suite-008", "done", 4, 5, 1, 0, 26, tmp_path / "gone"])
    (row,) = per_world(summary, Path("worlds/suite/index.csv"))
    assert row["lower_bound"] == bound and bound > 0
    assert row["arrival_time_untuned"] == pytest.approx(33.0) and row["arrival_time"] == pytest.approx(25.0)
    assert f"| 0.000 | 33.0 | 25.0 | {bound} |" in markdown([row, {**row, "world": "b", "gain": 0.5}])


def test_report_suite_writes_the_page_with_its_command_and_replaces_it_only_with_force(tables, tmp_path):
    from tests.runs_helpers import invoke, refused, snapshot

    summary, index = tables
    docs = tmp_path / "docs"
    res = invoke("report", "suite", tmp_path, "--index", index, "--docs", docs)
    assert res.exit_code == 0, res.output
    page = (docs / "suite-results.md").read_text()
    assert "pathplan report suite runs/suite" in page and "100,000 episodes" in page
    assert "**1 of 3** worlds; it lowers it on 1" in page  # suite-000 up, suite-002 down (GAINS)
    assert (docs / "suite-gain.png").stat().st_size > 10_000
    before = snapshot(docs)
    refused(invoke("report", "suite", tmp_path, "--index", index, "--docs", docs), "suite-results.md", "--force")
    refused(invoke("report", "suite", tmp_path, "--index", tmp_path / "no.csv", "--docs", docs), "--index", "no.csv")
    assert snapshot(docs) == before
    res = invoke("report", "suite", tmp_path, "--index", index, "--docs", docs, "--force", "--note", "here, today")
    assert res.exit_code == 0 and "here, today" in (docs / "suite-results.md").read_text()


def test_the_lower_bounds_of_docs_suite_results_are_arrival_bound_of_the_world_files():
    """Two rows of the page (the easiest and the hardest world) against the computation from their files."""
    from pathplan_cli.config import load_world
    from pathplan_cli.worldgen.lattice import arrival_bound

    rows = {
        line.split("|")[1].strip(): line.split("|")[-2].strip()
        for line in Path("docs/suite-results.md").read_text().splitlines()
        if line.startswith("| suite-")
    }
    assert len(rows) == 50
    for world in ("suite-008", "suite-033"):
        assert rows[world] == str(arrival_bound(load_world(f"worlds/suite/{world}.yaml")))
