"""The studies of docs/ as commands (`pathplan sweep SPEC`, then `pathplan report ...`) give the values the
scripts they replaced gave on the same seeds: each expected number below is what the old script printed
at this reduced size (scripts/weight_field_experiment.py, scripts/team_results.py, scripts/team_perrobot.py),
recorded before they were removed. The runs are deterministic by seed, so equal values at a small size
show that the pipeline is the same."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pathplan_cli.config import load_sweep
from pathplan_cli.runs.executors import InProcess
from pathplan_cli.runs.sweep import run_sweep
from tests.runs_helpers import invoke, refused, snapshot

ROOT = Path(__file__).resolve().parents[1]


def sweep(tmp_path: Path, name: str, text: str) -> Path:
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(text)
    out = tmp_path / f"out-{name}"
    res = run_sweep(load_sweep(spec), out, InProcess(), plots=False)
    assert [r.status for r in res.runs] == ["done"] * len(res.runs)
    return out


def test_the_weight_field_report_gives_the_old_scripts_values(tmp_path):
    out = sweep(
        tmp_path,
        "wf",
        "worlds: [box_and_door]\nepisodes: 2000\n"
        "grid: {objective.weight_field: [null, {cells: [2, 2]}], learning.seed: [0]}\n",
    )
    res = invoke("report", "weight-field", out, "--no-figures")
    assert res.exit_code == 0, res.output
    runs = json.loads((out / "report.json").read_text())["runs"]
    old = {  # scripts/weight_field_experiment.py at --episodes 2000: box_and_door-{global,2x2}-s0
        "box_and_door/weight_field=None_seed=0": (3.863332176125673, 4.991366607678341, 15, 1, 27.502),
        "box_and_door/weight_field=cells-2,2_seed=0": (3.8866991112505427, 4.991366607678341, 15, 4, 5.48225),
    }
    assert set(runs) == set(old)
    for name, (R, det_R, first, cells, steps) in old.items():
        r = runs[name]
        assert r["mean_R_last_10k"] == pytest.approx(R, abs=1e-12)
        assert r["deterministic_learned"]["R"] == pytest.approx(det_R, abs=1e-12)
        assert r["locality"]["first_differing_step"] == first and r["locality"]["first_step_5_apart"] is None
        assert r["visits"] == {"cells_used": cells, "median_steps_per_used_cell": pytest.approx(steps, abs=1e-12)}
    assert "| box_and_door | 2x2 | 3.887 ± 0.000 |" in res.output
    refused(invoke("report", "team", out), "one robot")  # each report refuses the other's runs


def test_the_team_report_gives_the_old_scripts_values(tmp_path):
    control = sweep(
        tmp_path,
        "control",
        "worlds: [team_swap]\nexperiment: team\nepisodes: 3000\n"
        "grid: {objective.interaction: [null], learning.seed: [0]}\n",
    )
    perrobot = sweep(
        tmp_path,
        "perrobot",
        "worlds: [team_swap]\nexperiment: team\nepisodes: 3000\n"
        "grid: {objective.weight_field: [{kind: robot}], learning.seed: [0]}\n",
    )
    args = ["report", "team", control, perrobot, "--eval", 300, "--window", 1000, "--json", tmp_path / "t.json"]
    res = invoke(*args, "--figures", "s", "--docs", tmp_path / "fig")
    assert res.exit_code == 0, res.output
    figures = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert figures == ["team_swap_s_learned.png"] and (tmp_path / "fig" / figures[0]).stat().st_size > 10_000
    refused(invoke(*args), "t.json", "--force")  # refused before any scoring
    c, p = json.loads((tmp_path / "t.json").read_text())
    # scripts/team_results.py, case "none (control)", and scripts/team_perrobot.py: 3000 episodes, --eval 300
    assert c["case"] == "experiment team, interaction: none (control)" and c["terms"] == ["goal", "smth", "clsn"]
    assert c["b_learned"] == pytest.approx([1.1357648385977994, 1.023697691755203, 0.998693544458754], abs=1e-12)
    assert c["before"]["R"] == pytest.approx(1.7785731660466297, abs=1e-12)
    assert c["after"]["R"] == pytest.approx(2.3417179691574925, abs=1e-12)
    assert c["after"]["robot_robot_collision_rate"] == pytest.approx(0.71)
    assert c["deterministic_after"]["makespan"] == 23 and c["deterministic_after"]["robot_robot_collisions"] == 2
    assert sum(p["b_learned"], []) == pytest.approx(
        [
            *(1.0165679076925787, 1.006831262975928, 1.0061536802578737, 1.0015160963517111),
            *(1.034189885569561, 1.0108218491029008, 1.0037149660341054, 0.9987459005645243),
        ],
        abs=1e-12,
    )
    assert p["before"]["R"] == pytest.approx(1.857100117129236, abs=1e-12)
    assert p["after"]["R"] == pytest.approx(2.0240964965775006, abs=1e-12)
    assert p["deterministic_after"]["makespan"] == 30
    # the learning curve is the log's: three windows of 1000, the last ending at the learned weights
    assert [w["episode"] for w in c["trace"]] == [1000, 2000, 3000]
    assert c["trace"][-1]["b"] == pytest.approx(c["b_learned"], abs=1e-12)
    refused(invoke("report", "weight-field", control, "--no-figures"), "team")


def test_report_commands_refuse_what_is_not_a_finished_sweep(tmp_path):
    before = snapshot(tmp_path)
    for sub in ("weight-field", "team", "suite"):
        refused(invoke("report", sub, tmp_path / "nope"), "nope", "summary.csv")
    assert snapshot(tmp_path) == before
    spec = tmp_path / "t.yaml"
    spec.write_text("methods: [cma]\nseeds: [0]\ncases: [{name: a, worlds: suite9, budgets: [100]}]\n")
    refused(invoke("report", "tuning", spec, "--out", tmp_path / "o", "--force"), "t.yaml", "cases[0].worlds", "suite9")
    spec.write_text("methods: [annealing]\nseeds: [0]\ncases: [{name: a, worlds: [fig1], budgets: [100]}]\n")
    refused(invoke("report", "tuning", spec, "--out", tmp_path / "o", "--force"), "t.yaml", "annealing", "cma, tpe")
    spec.write_text("methods: [cma]\nseeds: [0]\ncases: [{name: a, worlds: [fig1], budgets: [5]}]\n")
    refused(invoke("report", "tuning", spec, "--out", tmp_path / "o", "--force"), "t.yaml", "a/5/cma-s0", "--budget 5")
    assert not (tmp_path / "o").exists()
    refused(invoke("sweep", spec, "--out", tmp_path / "o"), "t.yaml", "a study of tunes", "pathplan report tuning")
    assert not (tmp_path / "o").exists()


def test_the_tuning_study_gives_the_old_scripts_tunes_and_fills_the_doc(tmp_path):
    spec = tmp_path / "tuning.yaml"
    spec.write_text(
        f"methods: [reinforce, cma]\nseeds: [0]\n"
        f"cases:\n  - {{name: fig1, worlds: [{ROOT / 'worlds/fig1.yaml'}], budgets: [2000], holdout: 500}}\n"
    )
    doc = tmp_path / "tuning.md"
    doc.write_text("intro\n<!-- tune:begin -->\nold\n<!-- tune:end -->\nafter\n")
    res = invoke("report", "tuning", spec, "--out", tmp_path / "t", "--doc", doc, "--docs", tmp_path)
    refused(res, "--force")  # the doc is rewritten: only with --force
    res = invoke("report", "tuning", spec, "--out", tmp_path / "t", "--doc", doc, "--docs", tmp_path, "--force")
    assert res.exit_code == 0, res.output
    # scripts/tune_comparison.py with fig1 at budget 2000, held-out 500, seed 0
    old = {
        "fig1/2000/reinforce-s0": ([0.9346587218507106, 0.8810743016638317, 1.194897661285262], 7.761388946904664),
        "fig1/2000/cma-s0": ([5.87265217687054, 1.3320736214384867, 45.64105055112616], 9.373664209881596),
        "fig1/fixed-s0": (None, 4.517156368309047),
    }
    for d, (w, R) in old.items():
        got = json.loads((tmp_path / "t" / d / "result.json").read_text())
        assert got["holdout"]["R"] == pytest.approx(R, abs=1e-12)
        assert w is None or got["weights"] == pytest.approx(w, abs=1e-12)
    text = doc.read_text()
    assert text.startswith("intro\n<!-- tune:begin -->\n### fig1") and text.endswith("<!-- tune:end -->\nafter\n")
    assert "| fig1 | 2,000 | cma | 9.37 |" in text and (tmp_path / "tuning-fig1-2000.png").stat().st_size > 10_000


def test_the_study_specs_load_and_make_the_runs_the_docs_report(tmp_path):
    from pathplan_cli.config.sweep import load_tune_study
    from pathplan_cli.runs.tune_study import tune_dirs

    specs = ROOT / "experiments" / "sweeps"
    runs = {"weight-field": 24, "team": 6, "team-together": 3, "team-control": 3, "team-safe": 6, "team-clip": 6}
    runs["team-perrobot"] = 6
    for name, n in runs.items():
        sw = load_sweep(specs / f"{name}.yaml")
        assert len(sw.points) == n and {p.experiment.learning.seed for p in sw.points} == {0, 1, 2}, name
    assert {p.experiment.learning.episodes for p in load_sweep(specs / "team-safe.yaml").points} == {200_000}
    # docs/tuning.md: "393 tunes"; the 20 suite worlds at ranks round(linspace(0, 49, 20)) of index.csv
    study = load_tune_study(specs / "tuning.yaml")
    assert len(tune_dirs(study, tmp_path)) == 393
    import csv

    import numpy as np

    with open(ROOT / "worlds/suite/index.csv") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["difficulty_rank"]))
    ranks = np.round(np.linspace(0, len(rows) - 1, 20)).astype(int)
    suite20 = next(g for g in study.groups if g.name == "suite20")
    assert [Path(f).name for f in suite20.files] == [rows[k]["file"] for k in ranks]
