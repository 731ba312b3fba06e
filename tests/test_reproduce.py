"""A shortened reproduction (`pathplan reproduce`, what `make reproduce` runs): the pipeline yields logs,
figures and a sensible before/after table.

The full 10^6-episode result is checked by `make reproduce`, not here."""

import subprocess
import sys
from pathlib import Path

from pathplan_cli.runlog import read_log

ROOT = Path(__file__).resolve().parents[1]


def test_short_reproduction_produces_logs_figures_and_table(tmp_path):
    docs, out = tmp_path / "docs", tmp_path / "runs"
    readme = tmp_path / "README.md"
    readme.write_text("before\n<!-- reproduce:begin -->\nold\n<!-- reproduce:end -->\nafter\n")
    cmd = [
        sys.executable,
        "-m",
        "pathplan_cli",
        "reproduce",
        str(ROOT / "worlds/fig1.yaml"),
        "--seed",
        "0",
        "--seed",
        "1",
    ]
    cmd += ["--episodes", "3000", "--out", str(out), "--docs", str(docs), "--readme", str(readme)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    for seed in (0, 1):
        log = read_log(out / f"seed-{seed}")
        assert len(log) == 3000 and log.experiment.learning.seed == seed
    for name in ("fig3_reward.png", "fig4_weights.png", "fig5_path_initial.png", "fig6_path_learned.png"):
        assert (docs / name).stat().st_size > 10_000, name
    table = (docs / "reproduction.md").read_text()
    assert (
        "| mean R before learning" in table
        and "| mean R, first" in table
        and "| collision of the unlearned deterministic path | t = 15 |" in table
    )
    text = readme.read_text()
    assert text.startswith("before\n") and text.endswith("after\n") and "old" not in text
    assert "| seed |" in text
    # the table's numbers are the logs' numbers: mean over seeds of each run's first window
    firsts = [read_log(out / f"seed-{s}").R[:1500].mean() for s in (0, 1)]
    cell = table.split("| mean R, first 1,500 learning episodes | (Fig. 3, lost) |")[1].splitlines()[0]
    assert cell.strip().startswith(f"{sum(firsts) / 2:.2f} ± ")


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "pathplan_cli", *args], capture_output=True, text=True, cwd=cwd)


def test_reproduce_refuses_a_missing_readme_and_existing_figures_before_any_run(tmp_path):
    res = _cli("reproduce", "--readme", "nope.md", "--out", "runs", cwd=tmp_path)
    assert res.returncode == 2 and "--readme nope.md" in res.stderr
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "fig4_weights.png").write_bytes(b"old")
    res = _cli("reproduce", str(ROOT / "worlds/fig1.yaml"), "--docs", "docs", "--out", "runs", cwd=tmp_path)
    assert res.returncode == 2 and "fig4_weights.png" in res.stderr and "--force" in res.stderr
    assert not (tmp_path / "runs").exists() and (tmp_path / "docs" / "fig4_weights.png").read_bytes() == b"old"
