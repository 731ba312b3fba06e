"""Search and score reconstructions of the paper's lost Fig. 1 (the chain in docs/world-search.md).

The paper's four findings are judged by pathplan_cli.analysis.findings (the same checks as
`make reproduce`), under experiments/paper.yaml:
  1. deterministic path at b0 = (1,1,1) collides at time 13-17 (paper: 15), arrives within ~20 steps;
  2. mean R of the stochastic policy at b0 within 4.35 +- 0.6 (paper: 4.35);
  3. online learning raises the last-10,000-episode mean R to >= 8.0 (paper: 8.17), the gain from
     the b0 estimate of (2) mostly R_dist, b3 growing - for every seed;
  4. the learned deterministic path does not collide and arrives no later than at b0.

    # score one world (full check: 10^6 episodes x 3 seeds, 2 workers; ~50 s CPU per seed)
    .venv/bin/python scripts/search_world.py score worlds/fig1.yaml --episodes 1000000 --seeds 0,1,2 --workers 2
    # random search of the parametrised family on criteria 1-2 (+ gradient and criterion-4 probes),
    # then learning proxies on the best
    .venv/bin/python scripts/search_world.py search --n 400 --proxy 100000 --top 5 --out /tmp/worlds
    # local search around a parameter file (the chain of docs/world-search.md)
    .venv/bin/python scripts/search_world.py search --around scripts/world_search/stage5_around_s4-185.json \
        --sigma 0.5 --n 300 --proxy 0 --out /tmp/worlds

Stochastic episodes (criterion 2, the predictor g, the learning runs) go through learn.run with a chunk
runner: ``kernels`` (pathplan_cli.fast.make_runner, the project's compiled path; always used for
criteria 1-2) or ``reference`` (learn.reference_chunk; slow: ~20 ms per episode) for the learning runs.
Deterministic paths (criteria 1 and 4) are the compiled argmin (ChunkRunner.deterministic, the argmin mode of
pathplan_cli/fast/loop.py), the same paths as evaluate.deterministic step for step (tests/test_fast_argmin.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import yaml

from pathplan_cli import fast as kernels
from pathplan_cli.analysis import findings as sc
from pathplan_cli.analysis.stats import expected_update, window_means
from pathplan_cli.config import Experiment, World, load_experiment, load_world, parse
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn import evaluate
from pathplan_cli.learn import reinforce as learn
from pathplan_cli.worldgen.family import family, perturb, sample_params

EXPERIMENT = "experiments/paper.yaml"


# ------------------------------------------------------------------------------ scoring
def dets(runner, exp: Experiment, weights) -> list[dict]:
    """The deterministic paths' outcomes (criteria 1 and 4), one per row of ``weights``, compiled."""
    b = runner.deterministic(exp, np.atleast_2d(np.asarray(weights, float)))
    return [
        {
            "arrival": b.arrival_time(i),
            "collisions": b.collision_steps(i),
            "clearance": float(b.min_clearance[i]),
            "steps": int(b.steps[i]),
        }
        for i in range(b.n)
    ]


def det(scene: Scene, exp: Experiment, weights) -> dict:
    """The deterministic path's outcome at one weight vector."""
    return dets(kernels.make_runner(scene), exp, weights)[0]


def c4(det0: dict, det1: dict) -> dict:
    return sc.crit4(det0["arrival"], det1["arrival"], det1["collisions"])


def quick_rank(c1: dict, c2: dict, t: sc.Targets = sc.TARGETS) -> float:
    """Distance from criteria 1-2 for a search (0 = ideal: collision at 15 and mean R 4.35)."""
    fc = c1["first_collision"]
    d_coll = 10.0 if fc is None else abs(fc - 15) / 2.0
    arr = c1["arrival"]
    d_arr = 10.0 if arr is None else max(0, arr - t.arrival_max)
    return d_coll + d_arr + abs(c2["mean_R"] - t.R_before) / t.R_before_tol


LEARNED_PROBE = [
    (b1, b2, b3) for b1 in (0.8, 1.1, 1.4, 1.7) for b2 in (0.05, 0.25, 0.45, 0.8) for b3 in (1.4, 1.6, 1.8, 2.0)
]
"""Weights seen at the end of 10^5-10^6-episode runs on worlds of this family: criterion 4 is probed on all."""


def quick(world: World, exp, n: int = 2000, seed: int = 12345) -> dict:
    """Criteria 1-2 (stochastic episodes at b0 through kernels.make_runner, without learning), plus the
    expected update per episode at b0 (mean R * sum_t e_k, over the same n)."""
    scene = Scene.build(world, exp)
    b0 = exp.objective.weights
    rn = kernels.make_runner(scene)
    det0, *probes = dets(rn, exp, [b0, *LEARNED_PROBE])
    o = evaluate.episodes_at(scene, exp, b0, n, seed, rn)
    c1, c2 = sc.crit1(det0["arrival"], det0["collisions"]), sc.crit2(o["R"].mean())
    c2["se"] = float(o["R"].std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan")
    c2["n"] = n
    # Cheap criterion-4 probe: how many typical learned weights (from proxies) pass (compiled paths).
    probe = round(10 * sum(int(c4(det0, d)["ok"]) for d in probes) / len(LEARNED_PROBE))  # 0..10
    g, ge = expected_update(o["R"], o["eligibility"])
    return {
        "c1": c1,
        "c2": c2,
        "rank": quick_rank(c1, c2),
        "R_time": float(o["R_time"].mean()),
        "R_dist": float(o["R_dist"].mean()),
        "N": float(o["steps"].mean()),
        "grad": g.tolist(),
        "grad_se": ge.tolist(),
        "coll_frac": float(o["collided"].mean()),
        "det0": det0,
        "probe4": probe,
    }


def learn_one(args: tuple) -> dict:
    """One seed's learning run + criteria 3-4.

    args: (world dict, experiment path, seed, episodes, runner, (R_time, R_dist) at b0 for the gains).
    """
    wd, exp_path, seed, episodes, runner, (rt0, rd0) = args
    world = parse(World, wd, "world")
    exp = load_experiment(exp_path)
    exp = exp.model_copy(update={"learning": exp.learning.model_copy(update={"seed": seed, "episodes": episodes})})
    scene = Scene.build(world, exp)
    t0 = time.time()
    chunks: list = []

    def sink(batch, state):
        k = batch.n
        chunks.append((batch.R[:k].copy(), batch.R_time[:k].copy(), batch.R_dist[:k].copy(), batch.b_after[:k].copy()))

    st = learn.LearnerState.start(exp)
    rn = kernels.make_runner(scene) if runner == "kernels" else learn.reference_chunk
    learn.run(scene, exp, st, episodes, runner=rn, chunk=1000, on_chunk=sink)
    R, Rt, Rd, B = (np.concatenate([c[i] for c in chunks]) for i in range(4))
    secs = time.time() - t0
    det0, det1 = dets(rn if runner == "kernels" else kernels.make_runner(scene), exp, [exp.objective.weights, B[-1]])
    win = sc.windows(R, Rt, Rd)
    b3 = sc.b3_course(exp.objective.weights[2], B)
    blk = sc.TARGETS.window if episodes >= 10 * sc.TARGETS.window else max(1, episodes // 10)
    curve = {k: window_means(v, blk)[1].tolist() for k, v in (("R", R), ("R_time", Rt), ("R_dist", Rd))}
    curve["b"] = B[blk - 1 :: blk].tolist()
    return {
        "seed": seed,
        "episodes": episodes,
        "runner": runner,
        "seconds": secs,
        "windows": win,
        "b_mid": B[len(B) // 2].tolist(),
        "b_final": B[-1].tolist(),
        "c3": sc.crit3(win["last"], {"R_time": rt0, "R_dist": rd0}, b3),
        "c4": c4(det0, det1),
        "det1": det1,
        "curve": curve,
    }


def score_world(
    wd: dict, exp_path: str, seeds: list[int], episodes: int, runner: str, workers: int, n_stoch: int
) -> dict:
    exp = load_experiment(exp_path)
    q = quick(parse(World, wd, "world"), exp, n=n_stoch)
    jobs = [(wd, exp_path, s, episodes, runner, (q["R_time"], q["R_dist"])) for s in seeds]
    if workers > 1 and len(jobs) > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(min(workers, 2, len(jobs))) as pool:
            runs = pool.map(learn_one, jobs)
    else:
        runs = [learn_one(j) for j in jobs]
    return {"quick": q, "runs": runs}


# ------------------------------------------------------------------------------- tables
def print_quick_row(i, q, extra=""):
    c1, c2 = q["c1"], q["c2"]
    print(
        f"{i:>5} {str(c1['first_collision']):>5} {str(c1['arrival']):>4} {c2['mean_R']:6.2f} {q['R_time']:5.2f} "
        f"{q['R_dist']:5.2f} {q['N']:5.1f} {q['coll_frac']:5.2f} "
        f"{q['grad'][0]:+7.2f} {q['grad'][1]:+7.2f} {q['grad'][2]:+7.2f} {q['probe4']:>3} {q['rank']:6.2f} {extra}"
    )


QUICK_HEAD = (
    f"{'world':>5} {'coll':>5} {'arr':>4} {'R0':>6} {'Rt0':>5} {'Rd0':>5} {'N0':>5} {'pcol':>5} "
    f"{'g1':>7} {'g2':>7} {'g3':>7} {'p4':>3} {'rank':>6}"
)


def print_report(name: str, res: dict) -> None:
    q = res["quick"]
    print(f"\n== {name}")
    print(
        f"criterion 1: first collision at t={q['c1']['first_collision']} (all {q['c1']['collisions']}), "
        f"arrival {q['c1']['arrival']}  -> {'PASS' if q['c1']['ok'] else 'FAIL'}"
    )
    print(
        f"criterion 2: mean R at b0 = {q['c2']['mean_R']:.3f} +- {q['c2']['se']:.3f} over {q['c2']['n']} episodes "
        f"(R_time {q['R_time']:.2f}, R_dist {q['R_dist']:.2f}, N {q['N']:.1f})  -> {'PASS' if q['c2']['ok'] else 'FAIL'}"
    )
    print(
        f"expected update per episode / eps at b0: g = {np.round(q['grad'], 3).tolist()} +- "
        f"{np.round(q['grad_se'], 3).tolist()}"
    )
    print(
        f"{'seed':>4} {'episodes':>9} {'R_first':>7} {'R_last':>6} {'Rt b0->l':>11} {'Rd b0->l':>11} "
        f"{'b_mid':>20} {'b_final':>20} {'c3':>4} | {'det1 coll':>9} {'arr':>3} {'clr':>5} {'c4':>4} {'secs':>6}"
    )
    for r in res["runs"]:
        c3, c4, first, last = r["c3"], r["c4"], r["windows"]["first"], r["windows"]["last"]
        print(
            f"{r['seed']:>4} {r['episodes']:>9} {first['R']:7.2f} {last['R']:6.2f} "
            f"{last['R_time'] - c3['gain_time']:5.2f}>{last['R_time']:5.2f} "
            f"{last['R_dist'] - c3['gain_dist']:5.2f}>{last['R_dist']:5.2f} "
            f"{str(np.round(r['b_mid'], 2).tolist()):>20} {str(np.round(r['b_final'], 2).tolist()):>20} "
            f"{'PASS' if c3['ok'] else 'FAIL':>4} | {str(c4['collisions']):>9} {str(c4['arrival']):>3} "
            f"{r['det1']['clearance']:5.1f} {'PASS' if c4['ok'] else 'FAIL':>4} {r['seconds']:6.0f}"
        )
        for k, c in (("3", c3), ("4", c4)):
            if not c["ok"]:
                print(f"     criterion {k}: {c['why']}")


# --------------------------------------------------------------------------------- main
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a1 = sub.add_parser("score", help="score world YAML files against criteria 1-4")
    a1.add_argument("worlds", nargs="+")
    a1.add_argument("--episodes", type=int, default=1_000_000, help="learning budget per seed (full check: 10^6)")
    a1.add_argument("--seeds", default="0,1,2")
    a1.add_argument("--workers", type=int, default=1, help="processes (at most 2)")
    a1.add_argument(
        "--runner",
        choices=["kernels", "reference"],
        default="kernels",
        help="of the learning runs (criteria 1-2: kernels)",
    )
    a1.add_argument("--stoch", type=int, default=4000, help="episodes for criterion 2")
    a1.add_argument("--json", default=None, help="write the results here")
    a2 = sub.add_parser("search", help="random search of the family on criteria 1-2, then learning proxies")
    a2.add_argument("--n", type=int, default=200)
    a2.add_argument("--seed", type=int, default=0)
    a2.add_argument("--stoch", type=int, default=1000)
    a2.add_argument("--top", type=int, default=5, help="learning proxies for this many best")
    a2.add_argument("--proxy", type=int, default=100_000, help="episodes per proxy run (0: none)")
    a2.add_argument("--out", default="/tmp/world-search")
    a2.add_argument(
        "--runner",
        choices=["kernels", "reference"],
        default="kernels",
        help="of the proxy runs (criteria 1-2: kernels)",
    )
    a2.add_argument("--params", default=None, help="JSON list of parameter dicts to score instead of sampling")
    a2.add_argument("--around", default=None, help="JSON parameter dict: sample neighbours of it instead")
    a2.add_argument("--sigma", type=float, default=1.0, help="neighbour spread for --around")
    for a in (a1, a2):
        a.add_argument("--experiment", default=EXPERIMENT)
    args = ap.parse_args()
    exp = load_experiment(args.experiment)

    if args.cmd == "score":
        allres = {}
        for wpath in args.worlds:
            wd = load_world(wpath).model_dump(mode="json")
            res = score_world(
                wd,
                args.experiment,
                [int(s) for s in args.seeds.split(",")],
                args.episodes,
                args.runner,
                args.workers,
                args.stoch,
            )
            print_report(wpath, res)
            allres[wpath] = res
        if args.json:
            Path(args.json).write_text(json.dumps(allres, indent=1))
        return

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    if args.params:
        plist = json.loads(Path(args.params).read_text())
    elif args.around:
        p0 = json.loads(Path(args.around).read_text())
        plist = [p0] + [perturb(p0, rng, args.sigma) for _ in range(args.n - 1)]
    else:
        plist = [sample_params(rng) for _ in range(args.n)]
    rows = []
    print(QUICK_HEAD)
    for i, p in enumerate(plist):
        wd = family(p)
        try:
            world = parse(World, wd, f"candidate {i}")
        except Exception as err:  # an obstacle on the start or goal
            print(f"{i:>5} invalid: {str(err).splitlines()[0][:60]}")
            continue
        q = quick(world, exp, n=args.stoch)
        score = q["rank"] + (0 if q["grad"][2] > 3 else 2) + (10 - q["probe4"]) * 0.3
        rows.append((score, i, p, wd, q))
        print_quick_row(i, q)
    rows.sort(key=lambda r: r[0])
    print("\nbest on criteria 1-2:")
    print(QUICK_HEAD)
    for _rank, i, p, wd, q in rows[: max(args.top, 10)]:
        print_quick_row(i, q)
        (out / f"cand{i:04d}.yaml").write_text(yaml.safe_dump(wd, sort_keys=False))
        (out / f"cand{i:04d}.json").write_text(json.dumps(p))
    if args.proxy > 0:
        for _rank, i, _p, wd, q in rows[: args.top]:
            r = learn_one((wd, args.experiment, 0, args.proxy, args.runner, (q["R_time"], q["R_dist"])))
            print_report(f"cand{i:04d}", {"quick": q, "runs": [r]})


if __name__ == "__main__":
    main()
