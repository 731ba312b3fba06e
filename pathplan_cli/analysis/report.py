"""The reproduction's comparison with the paper: one seed's scores and the Markdown table.

A :class:`SeedResult` holds what one run of Sect. 4's experiment gave (made by
``pathplan_cli.runs.reproduce.summarise``); :meth:`SeedResult.verdicts` judges it with
:mod:`pathplan_cli.analysis.findings`; :func:`table` renders paper vs this project.
Nothing is printed or written here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pathplan_cli.analysis import findings
from pathplan_cli.analysis.findings import PAPER


@dataclass
class SeedResult:
    seed: int
    run_dir: Path
    episodes: int
    window: int
    wall_seconds: float | None
    initial: list[float]
    final: list[float]
    before: dict[str, float]  # mean R, R_time, R_dist of the stochastic policy at the initial weights
    first: dict[str, float]  # ... over the first window of learning
    last: dict[str, float]  # ... over the last window
    b3: tuple[float, float, float]  # at the start, the midpoint and the end
    det_before: dict  # learn.evaluate.describe of the deterministic path at the initial weights
    det_after: dict  # ... at the learned weights
    curve: dict | None = None  # findings.curve of the run: Fig. 3's shape, judged as (a)-(e)

    def verdicts(self) -> dict[int | str, dict]:
        """The paper's four findings for this seed (:mod:`pathplan_cli.analysis.findings`), then
        Fig. 3's shape (a)-(e) where the run's curve is known."""
        b, a = self.det_before, self.det_after
        out: dict[int | str, dict] = {
            1: findings.crit1(b["arrival_time"], b["collision_steps"]),
            2: findings.crit2(self.before["R"]),
            3: findings.crit3(self.last, self.before, self.b3),
            4: findings.crit4(b["arrival_time"], a["arrival_time"], a["collision_steps"]),
        }
        if self.curve is not None:
            out.update(findings.curve_verdicts(self.curve))
        return out

    def criteria(self) -> dict[str, bool]:
        """``{label: ok}`` of :meth:`verdicts`, labelled by ``findings.LABELS`` and ``CURVE_LABELS``."""
        labels = {**findings.LABELS, **findings.CURVE_LABELS}
        return {labels[k]: v["ok"] for k, v in self.verdicts().items()}


def _ms(values: list[float], nd: int = 2) -> str:
    a = np.asarray(values, float)
    if len(a) == 1:
        return f"{a[0]:.{nd}f}"
    return f"{a.mean():.{nd}f} ± {a.std(ddof=1):.{nd}f}"


def _times(results: list[SeedResult], key: str, field: str) -> str:
    vals = []
    for r in results:
        d = getattr(r, key)
        v = d[field]
        if field == "collision_steps":
            v = ", ".join(map(str, v)) or "none"
        vals.append("timeout" if v is None else str(v))
    return " / ".join(vals) if len(set(vals)) > 1 else vals[0]


def _curve_rows(results: list[SeedResult], w: int) -> list[tuple[str, str, str]]:
    """Fig. 3 between its ends: the windows at 10 % and at half of the run (the paper gives no number)."""
    if any(r.curve is None for r in results):
        return []
    return [
        (
            f"mean R, {w:,} episodes ending at {frac} of the run",
            "(Fig. 3, lost)",
            _ms([r.curve[key]["R"] for r in results]),
        )
        for key, frac in (("early", "10 %"), ("mid", "50 %"))
    ]


def _b3_early_row(results: list[SeedResult]) -> list[tuple[str, str, str]]:
    if any(r.curve is None for r in results):
        return []
    return [("b3 at 10 % of the run", "(Fig. 4, lost)", _ms([r.curve["b3"][1] for r in results], 3))]


def table(results: list[SeedResult], bench_seconds: float | None = None, machine: str = "", workers: int = 1) -> str:
    """Paper vs this project, as Markdown (mean ± sd over seeds; per-seed values joined by /),
    then one row of verdicts per seed."""
    n = len(results)
    seeds = ", ".join(str(r.seed) for r in results)
    walls = [r.wall_seconds for r in results if r.wall_seconds is not None]
    w = results[0].window
    rows = [
        (
            "mean R before learning (stochastic policy at b = (1, 1, 1), 10,000 episodes)",
            "4.35",
            _ms([r.before["R"] for r in results]),
        ),
        (f"mean R, first {w:,} learning episodes", "(Fig. 3, lost)", _ms([r.first["R"] for r in results])),
        *_curve_rows(results, w),
        (f"mean R, last {w:,} episodes", "8.17", _ms([r.last["R"] for r in results])),
        (
            "R_time, before → last",
            "(not given)",
            f"{_ms([r.before['R_time'] for r in results])} → {_ms([r.last['R_time'] for r in results])}",
        ),
        (
            "R_dist, before → last",
            '(not given; "the increase comes from R_dist")',
            f"{_ms([r.before['R_dist'] for r in results])} → {_ms([r.last['R_dist'] for r in results])}",
        ),
        ("final b1", "(Fig. 4, lost)", _ms([r.final[0] for r in results], 3)),
        ("final b2", "(Fig. 4, lost)", _ms([r.final[1] for r in results], 3)),
        (
            "b3 at the midpoint → final",
            '(Fig. 4, lost; "grew gradually")',
            f"{_ms([r.b3[1] for r in results], 3)} → {_ms([r.b3[2] for r in results], 3)}",
        ),
        *_b3_early_row(results),
        (
            "collision of the unlearned deterministic path",
            "t = 15",
            "t = " + _times(results, "det_before", "collision_steps"),
        ),
        ("collisions of the learned deterministic path", "none", _times(results, "det_after", "collision_steps")),
        (
            "arrival time, unlearned → learned",
            '(not given; "without delaying")',
            f"{_times(results, 'det_before', 'arrival_time')} → {_times(results, 'det_after', 'arrival_time')}",
        ),
    ]
    if walls:
        n_ep = results[0].episodes
        label = "wall time for 10^6 episodes" if n_ep == 1_000_000 else f"wall time for {n_ep:,} episodes"
        paper = PAPER["wall_time"] + (" for 10^6" if n_ep != 1_000_000 else "")
        at_once = "one run at a time" if workers == 1 else f"{workers} runs at a time"
        per_run = f"{_ms(walls, 1)} s per run, {at_once}, with full logging ({machine})"
        rows.append((label, paper, per_run))
    if bench_seconds is not None:
        rows.append(("projected by `pathplan bench`", "", f"{bench_seconds:.0f} s"))
    lines = [
        f"| quantity | paper | this project ({n} seed{'s' if n > 1 else ''}: {seeds}) |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines.append("")
    labels = list(results[0].criteria())
    lines.append("| seed | " + " | ".join(labels) + " |")
    lines.append("| --- |" + " --- |" * len(labels))
    for r in results:
        lines.append(f"| {r.seed} | " + " | ".join("yes" if ok else "**no**" for ok in r.criteria().values()) + " |")
    return "\n".join(lines) + "\n"


def machine() -> str:
    """Cores, CPU model and Python version of this machine, for the tables' notes."""
    import os
    import platform

    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cpu = model or platform.processor() or platform.machine()
    return f"{os.cpu_count()} cores, {cpu}, Python {platform.python_version()}"


def replace_block(text: str, marker: str, block: str) -> tuple[str, bool]:
    """``text`` with what lies between ``<!-- marker:begin -->`` and ``<!-- marker:end -->`` replaced
    by ``block``; the flag says whether the markers were found."""
    import re

    pattern = rf"(<!-- {re.escape(marker)}:begin -->\n).*?(<!-- {re.escape(marker)}:end -->)"
    new, n = re.subn(pattern, lambda m: m[1] + block + m[2], text, flags=re.S)
    return new, bool(n)
