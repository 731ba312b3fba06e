"""The Fig. 1 search of docs/world-search.md still runs from scripts/ (no sys.path edit: the family of
candidate worlds is pathplan_cli.worldgen.family) and scores worlds/fig1.yaml as the doc reports."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from pathplan_cli.worldgen.family import family, perturb, sample_room

ROOT = Path(__file__).resolve().parents[1]


def test_search_world_score_gives_the_docs_criteria_1_and_2_for_fig1():
    cmd = [sys.executable, str(ROOT / "scripts/search_world.py"), "score", str(ROOT / "worlds/fig1.yaml")]
    res = subprocess.run([*cmd, "--episodes", "1000", "--seeds", "0", "--workers", "1"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    # docs/world-search.md, "Result": collision at t = 15, arrival at 21, mean R 4.439 +- 0.037 over 4000 episodes
    assert "criterion 1: first collision at t=15 (all [15]), arrival 21  -> PASS" in res.stdout
    assert "mean R at b0 = 4.439 +- 0.037 over 4000 episodes (R_time 6.64, R_dist 2.24, N 30.7)" in res.stdout


def test_the_family_makes_valid_worlds_and_its_neighbours_differ(tmp_path):
    from pathplan_cli.config import World, parse

    p = sample_room(np.random.default_rng(0))
    w = parse(World, family(p), "family member")
    q = perturb(p, np.random.default_rng(1), 0.5)
    assert w.arena.width == p["W"] and q != p and parse(World, family(q), "neighbour").arena.width == p["W"]
