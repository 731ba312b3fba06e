"""Every numeric option is checked at the CLI the same way: exit 2 naming the flag, nothing created."""

from __future__ import annotations

import pytest
from runs_helpers import SMALL, invoke

from pathplan_cli.cli import render


@pytest.fixture
def world(tmp_path):
    f = tmp_path / "small.yaml"
    f.write_text(SMALL)
    return f


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("opts")
    (d / "small.yaml").write_text(SMALL)
    res = invoke("learn", d / "small.yaml", "-n", 1000, "-o", d / "run", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    return d / "run"


# (command, flag, bad values); RUN stands for a run directory, WORLD for a world file.
CASES = [
    ("plan", "--seed", ["-1", "abc"]),
    ("plan", "--temperature", ["0", "-1", "abc", "nan"]),
    ("evaluate", "--episodes", ["1", "0", "-1", "abc"]),
    ("evaluate", "--seed", ["-1", "abc"]),
    ("evaluate", "--temperature", ["0", "-1", "abc"]),
    ("plot", "--window", ["0", "-1", "abc"]),
    ("replay", "--window", ["0", "-3", "abc"]),
    ("replay", "--episode", ["-1", "abc"]),
    ("bench", "--episodes", ["0", "-1", "abc"]),
    ("bench", "--repeats", ["0", "-1", "abc"]),
    ("bench", "--pipeline", ["-1", "abc"]),
    ("learn", "--episodes", ["0", "-1", "abc"]),
    ("learn", "--seed", ["-1", "abc"]),
    ("learn", "--temperature", ["0", "-1", "abc"]),
    ("learn", "--batch", ["0", "-1", "abc"]),
    ("learn", "--path-every", ["-1", "abc"]),
    ("learn", "--checkpoint-every", ["0", "-1", "abc"]),
]


def cases():
    for cmd, flag, values in CASES:
        for v in values:
            yield pytest.param(cmd, flag, v, id=f"{cmd}{flag}={v}")


@pytest.mark.parametrize("cmd, flag, value", list(cases()))
def test_a_bad_number_is_exit_2_naming_the_flag_and_creates_nothing(cmd, flag, value, world, run_dir, tmp_path):
    target = {"plot": [run_dir], "replay": [run_dir]}.get(cmd, [world])
    extra = {"learn": ["-o", tmp_path / "new", "-q", "--no-plots", "-n", "10"]}.get(cmd, [])
    if cmd == "learn" and flag == "--episodes":
        extra = extra[:-2]
    before = sorted(p.name for p in run_dir.iterdir())
    res = invoke(cmd, *target, *extra, f"{flag}={value}")
    text = " ".join(res.output.split())
    assert res.exit_code == 2, res.output
    assert flag in text, text
    assert "Traceback" not in res.output and "internal error" not in text
    assert not (tmp_path / "new").exists()
    assert sorted(p.name for p in run_dir.iterdir()) == before


@pytest.mark.parametrize("cmd", ["plan", "learn", "evaluate", "plot", "replay", "bench", "worlds"])
def test_flags_show_no_value_in_help(cmd):
    res = invoke(cmd, "--help")
    assert res.exit_code == 0 and "<bool>" not in res.output


def test_debug_is_a_global_flag():
    res = invoke("--help")
    assert "--debug" in res.output and "--version" in res.output


@pytest.mark.parametrize(
    "eps, shown",
    [
        (0.25, "0.2 ep/s"),
        (35.4, "35 ep/s"),
        (999.6, "1.0k ep/s"),
        (1234, "1.2k ep/s"),
        (18_000, "18k ep/s"),
        (2.5e6, "2.5M ep/s"),
    ],
)
def test_rates_keep_their_digits(eps, shown):
    assert render.fmt_rate(eps) == shown


def test_weights_keep_one_width_at_any_magnitude():
    widths = {len(render.fmt_weights(b)) for b in ([1, 1, 1], [1e10, -3e5, 1e-9], [-1234.5, 0, 7], [float("nan")] * 3)}
    assert widths == {29}
    assert "e+10" in render.fmt_weights([1e10, 1, 1])
