"""Search for a reconstruction of Fig. 1 whose learning curve has Fig. 3's shape (docs/world-search.md).

Three stages, each writing one JSON line per world to --out, so a stage can be stopped and its
file read by the next:

    # 1. screen many members of the room family at b0: compiled paths and stochastic episodes
    .venv/bin/python scripts/search_fig3.py screen --n 2000 --seed 0 --out /tmp/fig3/screen.jsonl
    # 2. learning proxies (10^5 episodes, seed 0) for the best-ranked screened worlds
    .venv/bin/python scripts/search_fig3.py proxy /tmp/fig3/screen.jsonl --top 30 --out /tmp/fig3/proxy.jsonl
    # 3. full runs (10^6 episodes, seeds 0-2) judged by the curve checks (a)-(e) and criteria 1-4
    .venv/bin/python scripts/search_fig3.py full /tmp/fig3/proxy.jsonl --top 3 --out /tmp/fig3/full.jsonl
    # the window means of full runs against the paper's two numbers
    .venv/bin/python scripts/search_fig3.py plot /tmp/fig3/full.jsonl --out docs/fig3_search_switch.png

Everything at b0 and every deterministic path goes through the compiled kernel
(``ChunkRunner.deterministic`` for the argmin paths), so a screened world costs about what its
stochastic episodes cost. The predictors of a slow but real learning signal (stage 1):

* ``g`` and ``g_se``: the mean over episodes at b0 of ``R * sum_t e_k(t)`` (the expected update per
  episode over epsilon, Eq. 13/16) and its standard error; ``t3 = g3 / g_se3``.
  ``10^6 * eps * g3 = 10 g3`` is b3's drift over a run at b0's gradient: Fig. 3's slow rise needs it
  small but real (about 0.05 < g3 < 1.5 with t3 > 2);
* ``p_good``: the fraction of episodes at b0 with R >= 8 (safe and quick): the rare successes
  whose correlation with the eligibility is the learning signal, when most episodes collide;
* ``R_up``: mean R at b = (1, 1, 2): what more repulsion would earn, the curve's reachable height;
* ``p4``: criterion 4 over 64 typical learned weights (the fraction that give a collision-free
  path arriving no later), with the compiled argmin paths.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pathplan_cli import fast
from pathplan_cli.analysis import findings as fd
from pathplan_cli.analysis.stats import expected_update
from pathplan_cli.config import World, load_experiment, parse
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn import evaluate
from pathplan_cli.learn import reinforce as learn
from pathplan_cli.worldgen.family import family, perturb, sample_room

EXPERIMENT = "experiments/paper.yaml"
B0 = np.array([1.0, 1.0, 1.0])
UP = np.array([1.0, 1.0, 2.0])
PROBE = np.array(
    [(b1, b2, b3) for b1 in (0.8, 1.1, 1.4, 1.7) for b2 in (0.05, 0.25, 0.45, 0.8) for b3 in (1.4, 1.8, 2.4, 3.0)]
)


def guided_room(rng: np.random.Generator, exp) -> dict:
    """A room-family member whose spike is put where the robot will be at t = 13-17: the argmin
    path at b0 in the empty room (compiled) gives r_t, and the spike's tip goes a few units beside
    the segment r_{t-1} -> r_t, its body pointing away from the path. Only a start within L of the
    walls makes the robot leave from rest; the empty room's path must arrive within 22 steps."""
    for _ in range(50):
        p = sample_room(rng)
        p["boxes"], p["discs"], p["slen"] = [], [], 0.0
        scene = Scene.build(parse(World, family(p), "candidate"), exp)
        b = fast.make_runner(scene).deterministic(exp, B0)
        a = b.arrival_time(0)
        if a is None or not 19 <= a <= 22:
            continue
        t = int(rng.integers(13, 18))
        r0, r1 = b.positions[0, t - 1], b.positions[0, t]
        s, g = np.array([p["sx"], p["sy"]], float), np.array([p["gx"], p["gy"]], float)
        u = (g - s) / np.linalg.norm(g - s)
        nrm = np.array([-u[1], u[0]])
        mid = r0 + rng.uniform(0.2, 0.8) * (r1 - r0)
        side = float(rng.choice([-1, 1]))
        tip = mid + side * rng.uniform(-2, 6) * nrm
        # express the tip in the family's coordinates: fraction along the line and offset
        p["f"] = float((tip - s) @ u / np.linalg.norm(g - s))
        p["off"] = float((tip - s) @ nrm)
        if p["off"] == 0:
            p["off"] = 1e-3
        p["slen"] = float(rng.uniform(30, 120))
        p["swid"] = float(rng.uniform(3, 16))
        p["ang"] = float(rng.uniform(-45, 45))
        if rng.random() < 0.5:  # a box or a disc beside the line, away from the spike
            p["boxes"] = [(float(rng.uniform(0.2, 0.8)), float(-np.sign(p["off"]) * rng.uniform(25, 70)),
                           float(rng.uniform(20, 60)), float(rng.uniform(20, 60)))]  # fmt: skip
        return p
    return sample_room(rng)


def det_row(batch, i: int) -> dict:
    return {"arrival": batch.arrival_time(i), "collisions": batch.collision_steps(i)}


def screen_one(p: dict, exp, n: int = 1000, seed: int = 12345) -> dict:
    """Stage 1 for one parameter dict: criterion 1, criterion 2, the predictors."""
    world = parse(World, family(p), "candidate")
    scene = Scene.build(world, exp)
    rn = fast.make_runner(scene)
    dets = rn.deterministic(exp, np.vstack([B0, PROBE]))
    d0 = det_row(dets, 0)
    c1 = fd.crit1(d0["arrival"], d0["collisions"])
    p4 = float(np.mean([fd.crit4(d0["arrival"], *det_row(dets, i).values())["ok"] for i in range(1, dets.n)]))
    o = evaluate.episodes_at(scene, exp, B0, n, seed, rn)
    g, ge = expected_update(o["R"], o["eligibility"])
    up = evaluate.episodes_at(scene, exp, UP, n // 2, seed, rn)
    return {
        "params": p,
        "c1": c1["ok"],
        "first_collision": c1["first_collision"],
        "arrival": c1["arrival"],
        "R0": float(o["R"].mean()),
        "R0_se": float(o["R"].std(ddof=1) / np.sqrt(n)),
        "R_time": float(o["R_time"].mean()),
        "R_dist": float(o["R_dist"].mean()),
        "pcol": float(o["collided"].mean()),
        "p_good": float((o["R"] >= 8.0).mean()),
        "N": float(o["steps"].mean()),
        "g": g.tolist(),
        "g_se": ge.tolist(),
        "t3": float(g[2] / ge[2]) if ge[2] > 0 else 0.0,
        "R_up": float(up["R"].mean()),
        "p4": p4,
    }


def rank(r: dict) -> float:
    """Smaller is better: criterion 1, R0 at 4.35, a weak but real b3 gradient, room to rise, p4."""
    s = 0.0 if r["c1"] else 3.0
    s += abs(r["R0"] - 4.35) / 0.25
    g3, t3 = r["g"][2], r["t3"]
    s += 0.0 if t3 > 2 else 2.0
    s += 0.0 if 0.05 < g3 < 1.5 else min(3.0, abs(np.log(max(g3, 1e-3) / 0.5)))
    s += max(0.0, 7.5 - r["R_up"]) / 1.5
    s += 2.0 * (1.0 - r["p4"])
    return float(s)


def learning_run(p: dict, exp, episodes: int, seed: int, window: int = 10_000) -> dict:
    """One learning run: the window means of R, R_time, R_dist, b after each window, the curve verdicts."""
    world = parse(World, family(p), "candidate")
    e = exp.model_copy(update={"learning": exp.learning.model_copy(update={"seed": seed, "episodes": episodes})})
    scene = Scene.build(world, e)
    rn = fast.make_runner(scene)
    cols = {k: [] for k in ("R", "R_time", "R_dist", "b_after")}

    def sink(batch, _state):
        for k in cols:
            cols[k].append(getattr(batch, k)[: batch.n].copy())

    t0 = time.process_time()
    learn.run(scene, e, learn.LearnerState.start(e), episodes, runner=rn, chunk=1000, on_chunk=sink)
    cpu = time.process_time() - t0
    a = {k: np.concatenate(v) for k, v in cols.items()}
    c = fd.curve(a["R"], a["R_time"], a["R_dist"], a["b_after"], 1.0, window)
    v = fd.curve_verdicts(c)
    dets = rn.deterministic(e, np.vstack([B0, a["b_after"][-1]]))
    d0, d1 = det_row(dets, 0), det_row(dets, 1)
    w = min(window, episodes)
    return {
        "params": p,
        "seed": seed,
        "episodes": episodes,
        "cpu_s": cpu,
        "windows": a["R"][: len(a["R"]) // w * w].reshape(-1, w).mean(1).round(4).tolist(),
        "b": a["b_after"][w - 1 :: w].round(4).tolist(),
        "curve": c,
        "ok": {k: x["ok"] for k, x in v.items()},
        "why": {k: x["why"] for k, x in v.items()},
        "c4": fd.crit4(d0["arrival"], d1["arrival"], d1["collisions"]),
        "c3": fd.crit3(
            c["last"], {"R_time": c["first"]["R_time"], "R_dist": c["first"]["R_dist"]}, (1.0, c["b3"][2], c["b3"][3])
        ),
    }


def _read(path: str) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a1 = sub.add_parser("screen")
    a1.add_argument("--n", type=int, default=1000)
    a1.add_argument("--seed", type=int, default=0)
    a1.add_argument("--episodes", type=int, default=1000, help="stochastic episodes at b0 per world")
    a1.add_argument("--around", default=None, help="a JSON line's params: screen neighbours of it instead")
    a1.add_argument("--sigma", type=float, default=1.0)
    a1.add_argument("--guided", action="store_true", help="put the spike where the empty room's path is at t=13-17")
    a2 = sub.add_parser("proxy")
    a2.add_argument("screened")
    a2.add_argument("--top", type=int, default=20)
    a2.add_argument("--episodes", type=int, default=100_000)
    a3 = sub.add_parser("full")
    a3.add_argument("proxied")
    a3.add_argument("--top", type=int, default=3)
    a3.add_argument("--seeds", default="0,1,2")
    a3.add_argument("--episodes", type=int, default=1_000_000)
    a4 = sub.add_parser("plot")
    a4.add_argument("runs")
    for a in (a1, a2, a3, a4):
        a.add_argument("--out", required=True)
        a.add_argument("--experiment", default=EXPERIMENT)
    args = ap.parse_args()
    exp = load_experiment(args.experiment)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)

    if args.cmd == "plot":
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
        for r in _read(args.runs):
            w = np.asarray(r["windows"])
            x = (np.arange(len(w)) + 1) * r["episodes"] / len(w)
            label = f"seed {r['seed']}"
            ax.plot(x, w, label=label)
            bx.plot(x, [b[2] for b in r["b"]], label=label)
        ax.axhline(4.35, color="grey", ls=":", label="paper: 4.35 before learning")
        ax.axhline(8.17, color="grey", ls="--", label="paper: 8.17 at the end")
        ax.set(xlabel="episode", ylabel="mean R per 10,000 episodes", title="R (Fig. 3's quantity)")
        bx.set(xlabel="episode", ylabel="b3", title="b3 (Fig. 4's)")
        ax.legend(fontsize=8)
        bx.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out, dpi=110)
        print(f"wrote {out}")
        return

    if args.cmd == "screen":
        rng = np.random.default_rng(args.seed)
        p0 = json.loads(args.around) if args.around else None
        t0 = time.process_time()
        with out.open("a") as f:
            for i in range(args.n):
                if p0:
                    p = perturb(p0, rng, args.sigma)
                else:
                    p = guided_room(rng, exp) if args.guided else sample_room(rng)
                try:
                    r = screen_one(p, exp, args.episodes)
                except Exception as err:  # an obstacle over the start or the goal: not a world
                    print(f"{i:5d} invalid: {str(err).splitlines()[0][:70]}", flush=True)
                    continue
                r["index"], r["rank"] = i, rank(r)
                f.write(json.dumps(r) + "\n")
                f.flush()
                print(
                    f"{i:5d} c1 {r['first_collision']!s:>4}/{r['arrival']!s:>4} R0 {r['R0']:.2f} Rt {r['R_time']:.2f} "
                    f"Rd {r['R_dist']:.2f} pcol {r['pcol']:.2f} g3 {r['g'][2]:+.2f} t3 {r['t3']:+.1f} "
                    f"Rup {r['R_up']:.2f} p4 {r['p4']:.2f} rank {r['rank']:.2f}",
                    flush=True,
                )
        print(f"screened {args.n} in {time.process_time() - t0:.0f} s CPU")
        return

    if args.cmd == "proxy":
        rows = sorted(_read(args.screened), key=lambda r: r["rank"])[: args.top]
        with out.open("a") as f:
            for r in rows:
                lr = learning_run(r["params"], exp, args.episodes, 0)
                lr["screen"] = {k: v for k, v in r.items() if k != "params"}
                f.write(json.dumps(lr) + "\n")
                f.flush()
                print(
                    f"#{r['index']} rank {r['rank']:.2f} R0 {r['R0']:.2f} g3 {r['g'][2]:+.2f}: windows "
                    f"{np.round(lr['windows'], 2).tolist()} b3 {lr['b'][-1][2]:.3f} ({lr['cpu_s']:.0f} s)",
                    flush=True,
                )
        return

    rows = _read(args.proxied)[: args.top]
    with out.open("a") as f:
        for r in rows:
            for s in [int(x) for x in args.seeds.split(",")]:
                lr = learning_run(r["params"], exp, args.episodes, s)
                lr["screen"] = r.get("screen")
                f.write(json.dumps(lr) + "\n")
                f.flush()
                w = lr["windows"]
                print(
                    f"#{r.get('screen', {}).get('index')} seed {s}: R {w[0]:.2f} {w[9]:.2f} {w[49]:.2f} {w[-1]:.2f} "
                    f"b3 {lr['curve']['b3']} ok {lr['ok']} c4 {lr['c4']['ok']} ({lr['cpu_s']:.0f} s)",
                    flush=True,
                )


if __name__ == "__main__":
    main()
