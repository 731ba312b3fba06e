"""Every size a user controls is bounded (docs/limits.md): each case is refused with
exit 2 and a short message naming the field and the limit, within bounded time and memory."""

from __future__ import annotations

import ast
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from pathplan_cli import config
from pathplan_cli.cli.app import app
from pathplan_cli.config import limits
from pathplan_cli.config.messages import shown
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.objective import Scene
from pathplan_cli.errors import PathplanError

ROOT = Path(__file__).resolve().parents[1]
WORLD = yaml.safe_load((ROOT / "worlds" / "fig1.yaml").read_text())
MEMORY = 1536 << 20  # address space of the subprocess cases
MAX_MESSAGE = 1024


def world_file(tmp_path: Path, text: str | None = None, **changes) -> Path:
    path = tmp_path / "w.yaml"
    path.write_text(text if text is not None else yaml.safe_dump({**WORLD, **changes}))
    return path


def refused(path: Path, *args: str) -> str:
    """Run ``pathplan plan PATH`` in-process; it must exit 2 with no traceback. The message."""
    res = CliRunner().invoke(app, ["plan", str(path), *args])
    assert res.exit_code == 2, (res.exit_code, res.output[-2000:])
    assert "Traceback" not in res.output
    assert len(res.output) < MAX_MESSAGE, len(res.output)
    return " ".join(res.output.split())  # undo the terminal's wrapping


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def refused_in_subprocess(path: Path | str, seconds: float = 30) -> str:
    """``python -m pathplan_cli plan PATH`` under a 1.5 GB address-space limit: exit 2, in time."""
    t0 = time.monotonic()
    res = subprocess.run(
        [sys.executable, "-m", "pathplan_cli", "plan", str(path)],
        preexec_fn=_limit_memory,
        capture_output=True,
        text=True,
        timeout=seconds,
        cwd=ROOT,
    )
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr and len(res.stderr) < MAX_MESSAGE
    assert time.monotonic() - t0 < seconds
    return " ".join(res.stderr.split())


# ------------------------------------------------------------------ files
@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_dev_zero_is_not_read():
    msg = refused_in_subprocess("/dev/zero", seconds=20)
    assert "/dev/zero: is a character device, not a file" in msg


def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    msg = refused_in_subprocess(fifo, seconds=20)  # opening it would block forever
    assert "is a named pipe, not a file" in msg


def test_20_mb_file(tmp_path):
    path = world_file(tmp_path, "description: " + "x" * (20 << 20) + "\n")
    msg = refused_in_subprocess(path)
    assert f"larger than the limit of {limits.MAX_FILE_BYTES:,} bytes" in msg


def test_alias_bomb(tmp_path):
    rows = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    rows += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    text = "\n".join(rows) + "\nname: *a8\n"
    msg = refused_in_subprocess(world_file(tmp_path, text), seconds=20)
    assert f"aliases expand to more than the limit of {limits.MAX_YAML_NODES:,} values" in msg


def test_harmless_aliases_are_fine(tmp_path):
    text = yaml.safe_dump(WORLD) + "x-shared: &c {v_max: 15, step: 1}\n"
    data = config.read_yaml(world_file(tmp_path, text.replace("x-shared", "_shared")))
    assert data["_shared"] == {"v_max": 15, "step": 1}
    assert config.read_yaml(world_file(tmp_path, "a: &a [1, 2]\nb: [*a, *a]\n")) == {"a": [1, 2], "b": [[1, 2]] * 2}


def test_deep_nesting(tmp_path):
    msg = refused(world_file(tmp_path, "name: " + "[" * 100 + "]" * 100 + "\n"))
    assert f"nested deeper than the limit of {limits.MAX_YAML_DEPTH} levels" in msg


def test_recursive_alias(tmp_path):
    assert "refers to the collection that holds it" in refused(world_file(tmp_path, "name: &a [*a]\n"))


def test_huge_integer(tmp_path):
    msg = refused(world_file(tmp_path, "max_steps: " + "9" * 5000 + "\n"))
    assert "w.yaml: a value cannot be read" in msg


def test_binary_file(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    assert f"{path}: not a text file (byte 0x89 at position 0 is not UTF-8)" in refused(path)


def test_directory_missing_and_unreadable(tmp_path):
    assert f"{tmp_path}: is a directory, not a file" in refused(tmp_path)
    assert "no such file" in refused(tmp_path / "nothing.yaml")
    inner = world_file(tmp_path)
    assert "a part of the path is a file" in " ".join(
        str(pytest.raises(PathplanError, config.read_yaml, inner / "x.yaml").value).split()
    )
    if os.geteuid() != 0:  # root reads everything
        inner.chmod(0)
        assert "permission denied" in refused(inner)


# ------------------------------------------------------------------ world
def test_candidates_v_max_500_step_001(tmp_path):
    path = world_file(tmp_path, candidates={"v_max": 500, "step": 0.01})
    msg = refused_in_subprocess(path)
    assert "`candidates`: v_max/step = 50000 gives about 7.9e+09 candidate velocities" in msg
    assert f"more than the limit of {limits.MAX_CANDIDATES:,}" in msg


def test_candidate_set_guards_before_allocating():
    t0 = time.monotonic()
    with pytest.raises(PathplanError, match="limit of 1,000,000"):
        candidate_set(500, 0.01)
    with pytest.raises(PathplanError, match="candidate velocities"):
        candidate_set(1e300, 1e-300)  # the ratio overflows to inf
    assert time.monotonic() - t0 < 1
    assert len(candidate_set(15, 1)) == 709  # the paper's set is untouched


def test_150k_obstacles(tmp_path):
    obstacles = [{"type": "circle", "center": [5 + i % 200, 60], "radius": 0.1} for i in range(150_000)]
    world = yaml.safe_dump({k: v for k, v in WORLD.items() if k != "obstacles"})
    rows = "".join(f"- {{type: circle, center: [{5 + i % 200}, 60], radius: 0.1}}\n" for i in range(150_000))
    msg = refused_in_subprocess(world_file(tmp_path, world + "obstacles:\n" + rows))
    assert "larger than the limit" in msg  # caught by the file size before anything is parsed
    t0 = time.monotonic()
    with pytest.raises(PathplanError) as err:
        config.parse(config.World, {**WORLD, "obstacles": obstacles}, "w")
    assert time.monotonic() - t0 < 5
    text = str(err.value)
    assert "`obstacles`" in text and f"at most {limits.MAX_OBSTACLES} items" in text and len(text) < MAX_MESSAGE


def test_polygon_with_100k_vertices(tmp_path):
    world = yaml.safe_dump({k: v for k, v in WORLD.items() if k != "obstacles"})
    vertices = ",".join(f"[{i % 99999},{i // 99999}]" for i in range(100_000))
    path = world_file(tmp_path, world + f"obstacles:\n- type: polygon\n  vertices: [{vertices}]\n")
    assert path.stat().st_size <= limits.MAX_FILE_BYTES  # so the vertex limit is what refuses it
    msg = refused_in_subprocess(path)
    assert "`obstacles[0].vertices`" in msg and f"at most {limits.MAX_POLYGON_VERTICES} items" in msg


def _ngon(cx: float, cy: float, n: int) -> list[list[float]]:
    return [[cx + math.cos(2 * math.pi * k / n), cy + math.sin(2 * math.pi * k / n)] for k in range(n)]


def test_total_vertices():
    each = limits.MAX_POLYGON_VERTICES
    count = limits.MAX_TOTAL_VERTICES // each + 1
    obstacles = [{"type": "polygon", "vertices": _ngon(30 + 15 * i, 100, each)} for i in range(count)]
    with pytest.raises(PathplanError) as err:
        config.parse(config.World, {**WORLD, "obstacles": obstacles}, "w.yaml")
    assert f"{count * each:,} polygon vertices in all" in str(err.value)
    assert f"limit of {limits.MAX_TOTAL_VERTICES:,}" in str(err.value)


def test_big_polygon_is_checked_quickly():
    t0 = time.monotonic()
    ob = {"type": "polygon", "vertices": _ngon(100, 100, limits.MAX_POLYGON_VERTICES)}
    config.parse(config.World, {**WORLD, "obstacles": [ob]}, "w")
    assert time.monotonic() - t0 < 5


def test_coordinates_are_bounded(tmp_path):
    msg = refused(world_file(tmp_path, arena={"width": 1e300, "height": 250}))
    assert "`arena.width`" in msg and "less than or equal to 1000000" in msg
    assert "`initial_velocity[0]`" in refused(world_file(tmp_path, initial_velocity=[-1e7, 0]))


def test_one_mb_description(tmp_path):
    msg = refused(world_file(tmp_path, description="d" * 1_000_000))
    assert "`description`" in msg and f"at most {limits.MAX_DESCRIPTION_CHARS} characters" in msg
    assert "(1,000,000 characters)" in msg


def test_long_name_and_unknown_keys(tmp_path):
    assert f"at most {limits.MAX_NAME_CHARS} characters" in refused(world_file(tmp_path, name="n" * 201))
    data = {**WORLD, **{f"k{i}" * 30: 1 for i in range(5000)}}
    msg = refused(world_file(tmp_path, yaml.safe_dump(data)))
    assert "more errors" in msg


def test_giant_list_value_is_shortened(tmp_path):
    msg = refused(world_file(tmp_path, start=list(range(100_000))))
    assert "`start`" in msg and "(100,000 items)" in msg


# -------------------------------------------------------------- experiment
def experiment_file(tmp_path: Path, **sections) -> Path:
    path = tmp_path / "e.yaml"
    path.write_text(yaml.safe_dump(sections))
    return path


def test_weights_1e308(tmp_path):
    exp = experiment_file(tmp_path, objective={"weights": [1e308, 1, 1]})
    msg = refused(ROOT / "worlds" / "fig1.yaml", "-e", str(exp))
    assert "`objective.weights[0]`" in msg and "less than or equal to 1000000" in msg
    msg = refused(ROOT / "worlds" / "fig1.yaml", "--weights", "1e308,1,1")
    assert "`--weights[0]`" in msg and "1000000" in msg
    res = CliRunner().invoke(app, ["learn", "-n", "10", "--weights", "1e308,1,1", "--out", str(tmp_path / "r")])
    assert res.exit_code == 2 and "Traceback" not in res.output and "1000000" in res.output


def test_nan_weight_in_experiment(tmp_path):
    path = tmp_path / "e.yaml"
    path.write_text("objective: {weights: [.nan, 1, 1]}\n")
    assert "finite number" in refused(ROOT / "worlds" / "fig1.yaml", "-e", str(path))


def test_tiny_temperature(tmp_path):
    exp = experiment_file(tmp_path, policy={"temperature": 1e-300})
    msg = refused(ROOT / "worlds" / "fig1.yaml", "-e", str(exp))
    assert "`policy.temperature`" in msg and f"at least {limits.MIN_TEMPERATURE:g}" in msg
    assert "`--temperature`" in refused(ROOT / "worlds" / "fig1.yaml", "-T", "1e-300")


@pytest.mark.parametrize(
    "sections, field",
    [
        ({"objective": {"D_clsn": 1e300}}, "objective.D_clsn"),
        ({"objective": {"L": 1e300}}, "objective.L"),
        ({"learning": {"episodes": 10**10}}, "learning.episodes"),
        ({"learning": {"seed": 2**64}}, "learning.seed"),
        ({"learning": {"epsilon": 1e300}}, "learning.epsilon"),
        ({"reward": {"c1": 1e300}}, "reward.c1"),
    ],
)
def test_experiment_magnitudes(tmp_path, sections, field):
    msg = refused(ROOT / "worlds" / "fig1.yaml", "-e", str(experiment_file(tmp_path, **sections)))
    assert f"`{field}`" in msg and "less than or equal to" in msg


def test_batch_times_steps():
    world = config.parse(config.World, {**WORLD, "max_steps": 100_000}, "w")
    exp = config.parse(config.Experiment, {"learning": {"batch": 1000, "episodes": 1000}}, "e")
    with pytest.raises(PathplanError, match="limit of 10,000,000"):
        Scene.build(world, exp)


def test_largest_values_keep_energy_finite():
    """At every limit at once the objective stays far from float64's range (docs/limits.md)."""
    L = limits.MAX_LENGTH
    E_max = max(L**2, (L + L * math.sqrt(2)) ** 2, limits.MAX_CONSTANT)
    assert 3 * limits.MAX_WEIGHT * E_max < 1e20
    assert 3 * limits.MAX_WEIGHT * E_max / limits.MIN_TEMPERATURE < 1e30
    v = np.array([[L, 0.0], [-L, 0.0]])
    from pathplan_cli.core.objective import energy, smoothness_term

    E = np.stack([v[:, 0] ** 2, smoothness_term(v, np.array([L, L])), np.full(2, limits.MAX_CONSTANT)], axis=1)
    assert np.isfinite(energy(E, np.full(3, limits.MAX_WEIGHT))).all()


# ------------------------------------------------------------------ shown
@pytest.mark.parametrize(
    "value",
    ["x" * 10**6, list(range(10**6)), [[list(range(100))] * 100] * 100, {str(i): i for i in range(10**5)}, 10**200],
)
def test_shown_is_short(value):
    assert len(shown(value)) <= 100


def test_shown_keeps_short_values():
    assert shown("fig1") == "'fig1'" and shown([1, 2]) == "[1, 2]" and shown(1.5) == "1.5"


def test_limits_module_imports_only_errors():
    """The models import the limits; the limits bring nothing else of the project with them."""
    tree = ast.parse((ROOT / "pathplan_cli" / "config" / "limits.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in imported if m and m.startswith("pathplan")} == {"pathplan_cli.errors"}
