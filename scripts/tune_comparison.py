"""Is REINFORCE a good tuner? Every method of `pathplan tune` at equal episode budgets; writes docs/tuning.md's tables.

.venv/bin/python scripts/tune_comparison.py run --out runs/tune-comparison      # resumable: finished tunes are kept
.venv/bin/python scripts/tune_comparison.py report --out runs/tune-comparison   # tables + figures into docs/

What is run (each tune through `pathplan_cli.runs.tune.tune`, the function behind
`pathplan tune`, one process, one tune at a time), in this order, so that a run
stopped early has the cheap parts complete:

1. fig1: budgets 1e4 and 1e5, seeds 0-2, every method; held-out 10,000 episodes;
2. suite20 (20 suite worlds all together): budget 1e4, seeds 0-2; held-out 1,000 per world;
3. each suite world alone: budget 1e4, seeds 0-2; held-out 1,000;
4. suite20 together at 1e5, seeds 0-2;
5. fig1 at 1e6, seeds 0-2;
6. suite20 together again at 1e4 and 1e5 with 10 episodes per world per score
   instead of 100 (``suite20-n10``): ten times the scores for the black-box tuners.

The 20 suite worlds are those at 20 evenly spaced difficulty ranks of
worlds/suite/index.csv (round(linspace(0, 49, 20))). A tune directory without
its result.json (a stopped tune) is removed and run again.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import platform
import re
import shutil
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pathplan_cli import config  # noqa: E402
from pathplan_cli.analysis import tune_report  # noqa: E402
from pathplan_cli.learn.scoring import Worlds  # noqa: E402
from pathplan_cli.runs import tune as tn  # noqa: E402

METHODS = ("reinforce", "random", "cma", "tpe")
SEEDS = (0, 1, 2)
N = 100  # episodes per world per score (TPE: raised to cap its trials at 200)
DOC = ROOT / "docs" / "tuning.md"
BEGIN, END = "<!-- tune:begin -->", "<!-- tune:end -->"


def suite20() -> list[Path]:
    with open(ROOT / "worlds/suite/index.csv") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["difficulty_rank"]))
    ranks = np.round(np.linspace(0, len(rows) - 1, 20)).astype(int)
    return [ROOT / "worlds/suite" / rows[k]["file"] for k in ranks]


def plan() -> list[tuple[str, list[Path], int, int, int]]:
    """(world-set name, world files, budget, holdout, n) in the order run."""
    fig1 = [ROOT / "worlds/fig1.yaml"]
    s20 = suite20()
    out = [("fig1", fig1, b, 10_000, N) for b in (10_000, 100_000)]
    out.append(("suite20", s20, 10_000, 1000, N))
    out += [(f"alone/{p.stem}", [p], 10_000, 1000, N) for p in s20]
    out.append(("suite20", s20, 100_000, 1000, N))
    out.append(("fig1", fig1, 1_000_000, 10_000, N))
    out += [("suite20-n10", s20, b, 1000, 10) for b in (10_000, 100_000)]  # 10 episodes per world per score
    return out


def run(out: Path) -> None:
    e = config.load_experiment("paper")
    for name, files, budget, holdout, n in plan():
        worlds = [config.load_world(f) for f in files]
        ws = None
        for seed in SEEDS:
            for method in ("fixed", *METHODS):
                d = out / name / (f"fixed-s{seed}" if method == "fixed" else f"{budget}/{method}-s{seed}")
                if (d / "result.json").exists():
                    continue
                if d.exists():
                    shutil.rmtree(d)  # a stopped tune of this script: run it again
                ws = ws or Worlds(worlds, e)
                spec = tn.Spec(method, 0 if method == "fixed" else budget, seed, n, holdout=holdout)
                t0 = time.perf_counter()
                res = tn.tune(worlds, e, spec, d, prepared=ws, plots=False)
                total = time.perf_counter() - t0
                doc = json.loads((d / "result.json").read_text())
                doc["total_seconds"] = total  # tuning and held-out scoring
                (d / "result.json").write_text(json.dumps(doc, indent=2))
                print(
                    f"{time.strftime('%H:%M:%S')} {name} {budget} {method} s{seed}: R {res.holdout['R']:.3f} "
                    f"used {res.used} tune {res.wall_seconds:.1f}s total {total:.1f}s load {os.getloadavg()[0]:.2f}",
                    flush=True,
                )


def records(out: Path) -> list[dict]:
    recs = []
    for f in sorted(out.rglob("result.json")):
        doc = json.loads(f.read_text())
        rel = f.parent.relative_to(out).parts
        worlds = "/".join(rel[:-2]) if doc["method"] != "fixed" else "/".join(rel[:-1])
        recs.append(
            {
                "worlds": worlds,
                "budget": doc["budget"] if doc["method"] != "fixed" else 0,
                "method": doc["method"],
                "seed": doc["seed"],
                "R": doc["holdout"]["R"],
                "se": doc["holdout"]["se"],
                "weights": doc["weights"],
                "wall": doc["wall_seconds"],
                "curve": tune_report.read_holdout(f.parent / "holdout.csv"),
                "dir": f.parent,
                "collision": doc["holdout"].get("collision_rate"),
                "arrival": doc["holdout"].get("arrival_rate"),
                "holdout": (doc["holdout"]["episodes_per_world"], doc["holdout"]["seed"]),
            }
        )
    return recs


def fill_rates(recs: list[dict], out: Path) -> None:
    """Held-out collision and arrival rates of tunes made before result.json held them: the same
    held-out episodes scored again (cached in OUT/rates.json)."""
    path = out / "rates.json"
    cache = json.loads(path.read_text()) if path.exists() else {}
    worlds: dict[str, Worlds] = {}
    for r in recs:
        if r["collision"] is not None:
            continue
        key = str(r["dir"].relative_to(out))
        if key not in cache:
            if r["worlds"] not in worlds:
                files = sorted((r["dir"] / "worlds").glob("*.yaml"))
                e = config.load_experiment(r["dir"] / "experiment.yaml")
                worlds[r["worlds"]] = Worlds([config.load_world(f) for f in files], e)
            n, seed = r["holdout"]
            s = worlds[r["worlds"]].score(np.asarray(r["weights"]), n, seed)
            if abs(s.mean - r["R"]) > 0:
                raise AssertionError(f"{key}: held-out R {s.mean} scored again, {r['R']} in result.json")
            cache[key] = [s.collision_rate, s.arrival_rate]
            path.write_text(json.dumps(cache))
        r["collision"], r["arrival"] = cache[key]


def failures(recs: list[dict]) -> list[str]:
    """Tunes whose returned weights score below the untuned weights beyond 2 s.e., or whose weights left (0, inf)."""
    fixed = {(r["worlds"], r["seed"]): r for r in recs if r["method"] == "fixed"}
    out = []
    for r in recs:
        f = fixed.get((r["worlds"], r["seed"]))
        if r["method"] == "fixed" or f is None:
            continue
        w = np.asarray(r["weights"])
        bad = []
        if not np.isfinite(w).all() or (w <= 0).any():
            bad.append("a weight left (0, inf)")
        if r["R"] < f["R"] - 2 * np.hypot(r["se"], f["se"]):
            bad.append(f"held-out R {r['R']:.3f} below the untuned {f['R']:.3f}")
        if bad:
            ws = ", ".join(f"{x:.3g}" for x in w)
            out.append(
                f"| {r['worlds']} | {r['budget']:,} | {r['method']} | {r['seed']} | b = ({ws}) | {'; '.join(bad)} |"
            )
    return out


def alone_table(recs: list[dict]) -> str:
    """Each suite world alone: per method, the mean over worlds of the seed-mean held-out R, on how many
    worlds it is the best tuner (within 0.02 of the best: ties count for each), its collision rate."""
    alone = [r for r in recs if r["worlds"].startswith("alone/")]
    worlds = sorted({r["worlds"] for r in alone})
    methods = ["fixed", *METHODS]

    def mean(w: str, m: str, key: str = "R") -> float:
        return float(np.mean([r[key] for r in alone if r["worlds"] == w and r["method"] == m] or [np.nan]))

    top = {w: max(mean(w, m) for m in METHODS) for w in worlds}
    lines = [
        f"| method | mean over the {len(worlds)} worlds of held-out R (seed means) | worlds where it is the best tuner (ties: each) "
        "| worlds where it beats fixed by > 0.1 | held-out collision rate (mean) | arrival rate (mean) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in methods:
        vals = [mean(w, m) for w in worlds]
        wins = sum(mean(w, m) >= top[w] - 0.02 for w in worlds) if m != "fixed" else "-"
        gain = sum(mean(w, m) > mean(w, "fixed") + 0.1 for w in worlds) if m != "fixed" else "-"
        coll = np.nanmean([mean(w, m, "collision") for w in worlds])
        arr = np.nanmean([mean(w, m, "arrival") for w in worlds])
        lines.append(f"| {m} | {np.nanmean(vals):.3f} | {wins} | {gain} | {coll:.0%} | {arr:.0%} |")
    per = [
        "",
        "Per world: held-out R (seed mean), and in brackets the collision rate; bold: within 0.02 of the best tuner.",
        "",
        "| world | " + " | ".join(methods) + " |",
        "| --- |" + " --- |" * len(methods),
    ]
    for w in worlds:
        cells = []
        for m in methods:
            c = f"{mean(w, m):.2f} ({mean(w, m, 'collision'):.0%})"
            cells.append(f"**{c}**" if m != "fixed" and mean(w, m) >= top[w] - 0.02 else c)
        per.append(f"| {w.removeprefix('alone/')} | " + " | ".join(cells) + " |")
    return "\n".join(lines + per) + "\n"


def weights_table(recs: list[dict]) -> str:
    """The returned weights, mean over seeds (min-max), per budget and method."""
    lines = ["| budget | method | b1 | b2 | b3 |", "| --- | --- | --- | --- | --- |"]
    keys = sorted({(r["budget"], ("fixed", *METHODS).index(r["method"]), r["method"]) for r in recs})
    for budget, _, m in keys:
        w = np.array([r["weights"] for r in recs if r["budget"] == budget and r["method"] == m])
        cells = [f"{w[:, k].mean():.3g} ({w[:, k].min():.3g}–{w[:, k].max():.3g})" for k in range(3)]
        lines.append(f"| {budget:,} | {m} | " + " | ".join(cells) + " |")
    return "Returned weights, mean over seeds (min–max):\n\n" + "\n".join(lines) + "\n"


def report(out: Path) -> None:
    recs = records(out)
    fill_rates(recs, out)
    docs = ROOT / "docs"
    parts = []
    for worlds in ("fig1", "suite20", "suite20-n10"):
        rs = [r for r in recs if r["worlds"] == worlds]
        if not rs:
            continue
        fixed = [r for r in rs if r["method"] == "fixed"]
        tuned = [r for r in rs if r["method"] != "fixed"]
        rows = tune_report.summary_rows(tuned + fixed)
        rows.sort(key=lambda r: (r["budget"], ("fixed", *METHODS).index(r["method"])))
        parts.append(f"### {worlds}\n\n" + tune_report.markdown(rows) + "\n" + weights_table(tuned + fixed))
        for budget in sorted({r["budget"] for r in tuned}):
            curves = {m: [r["curve"] for r in tuned if r["budget"] == budget and r["method"] == m] for m in METHODS}
            curves = {m: c for m, c in curves.items() if c}
            curves["fixed"] = [r["curve"] for r in fixed]
            png = docs / f"tuning-{worlds}-{budget}.png"
            tune_report.curve_figure(curves, png, title=f"{worlds}, budget {budget:,} episodes", budget=budget)
            parts.append(f"![{worlds}, budget {budget:,}]({png.name})\n")
    if any(r["worlds"].startswith("alone/") for r in recs):
        parts.append("### Each of the 20 suite worlds alone, budget 10,000\n\n" + alone_table(recs))
    fails = failures(recs)
    parts.append(
        "### Tunes that failed (returned weights worse than untuned beyond 2 s.e., or a weight out of (0, inf))\n\n"
        + (
            "| worlds | budget | method | seed | returned | why |\n| --- | --- | --- | --- | --- | --- |\n"
            + "\n".join(fails)
            + "\n"
            if fails
            else "none\n"
        )
    )
    sha = hashlib.sha256((ROOT / "worlds/fig1.yaml").read_bytes()).hexdigest()
    parts.append(
        f"Tunes: {len(recs)}. worlds/fig1.yaml sha256 `{sha}`. Machine: {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}; written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.\n"
    )
    text = DOC.read_text()
    body = f"{BEGIN}\n" + "\n".join(parts) + f"{END}"
    DOC.write_text(re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _m: body, text, flags=re.S))
    print(f"wrote {DOC}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report", "plan"])
    ap.add_argument("--out", type=Path, default=ROOT / "runs/tune-comparison")
    a = ap.parse_args()
    if a.what == "plan":
        for name, files, budget, holdout, n in plan():
            print(name, len(files), budget, holdout, n)
    elif a.what == "run":
        run(a.out)
    else:
        report(a.out)


if __name__ == "__main__":
    main()
