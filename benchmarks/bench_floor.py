"""The floor of one candidate step, and where the compiled loop's time goes: ``python benchmarks/bench_floor.py``.

Both on the states of real episodes: ``--episodes`` learning episodes of the world (fig1 by
default) at the experiment's initial weights are run through the compiled loop, and every
step's (position, previous velocity) is kept.

* ``floor``: a minimal numba step on those states, what one step must cost here: the
  energies ``E_v`` of all K candidates from tabulated distances (one pass, fused with the
  minimum), the Boltzmann weights ``exp(-(E_v - min)/T)`` of the candidates within the
  cut of the minimum (the others weigh < e^-40), and one inverse-CDF draw.
* ``profile``: each piece of :mod:`pathplan_cli.fast.step` that the loop calls per robot
  step, timed alone over the same states (each in its own compiled loop), and the whole
  loop (``fast.make_runner``) on the same episodes; the rest of the loop (segment test,
  eligibility, update, record) is the loop's time less the pieces'.

Times are this thread's CPU time, the least of ``--repeats``, in ns per candidate per step.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from numba import njit

from pathplan_cli import config, fast
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.fast import step
from pathplan_cli.fast.structs import Work
from pathplan_cli.learn.reinforce import LearnerState

ROOT = Path(__file__).resolve().parent.parent
CUT = step.EXP_CUT


@njit(cache=True, nogil=True)
def floor(dg, ec, ny, base, dgr, pvx, pvy, b, col_vx, col_h, col_k0, cvy, inv_T, u, d_off, d_all, Ev, w, wbits):
    """The least work of a step, for every state ``s``: E_v of all K candidates from the tables (one
    pass, column by column of the window, nothing else stored) and their minimum (8 lanes); the
    weights of the candidates that matter (``d_all[d_off[s]:d_off[s+1]]``, their ``E_v - min``,
    found beforehand: no selection) by the loop's vectorised exp; their total (4 lanes) and one draw (a walk to the target)."""
    picks = 0.0
    for s in range(len(base)):
        for c in range(len(col_h)):
            dx = col_vx[c] - pvx[s]
            dx2 = dx * dx
            h = col_h[c]
            k0 = np.uint64(col_k0[c])
            cb = np.uint64(base[s] + c * ny - h)
            for j in range(np.uint64(2 * h + 1)):
                g = dg[cb + j] - dgr[s]
                dy = cvy[k0 + j] - pvy[s]
                Ev[k0 + j] = (abs(g) * g) * b[0] + (dx2 + dy * dy) * b[1] + ec[cb + j] * b[2]
        m = step.min_lanes(Ev)
        lo, n = d_off[s], d_off[s + 1] - d_off[s]
        step.weights(d_all[lo:], inv_T, n, w, wbits, wbits.view(np.float64))
        t0 = t1 = t2 = t3 = 0.0
        for k in range(0, n - 3, 4):  # 4 lanes (w is padded with zeros)
            t0 += w[k]
            t1 += w[k + 1]
            t2 += w[k + 2]
            t3 += w[k + 3]
        for k in range(n - n % 4, n):
            t0 += w[k]
        total = (t0 + t1) + (t2 + t3)
        target = u[s] * total
        c = 0.0
        j = n - 1
        for k in range(n):
            c += w[k]
            if c > target:
                j = k
                break
        picks += j + m
    return picks


@njit(cache=True, nogil=True)
def _pieces(dg, ec, ny, base, dgr, pvx, pvy, b, col_vx, col_h, col_k0, cvx, cvy, inv_T, u, wk, phase):
    """Run the pieces up to ``phase`` (1 energies .. 6 draw) for every state; the caller differences them."""
    Eg, Ec, Ev, surv, dE, wt, block_sums, exp_bits, exp_scale, Erep, Eatt = wk
    acc = 0.0
    for s in range(len(base)):
        step.energy_window(dg, ec, ny, base[s], dgr[s], pvx[s], pvy[s], b[0], b[1], b[2], col_vx, col_h, col_k0, cvy,
                           Eg, Ec, Ev)  # fmt: skip
        if phase < 2:
            continue
        mn = step.min_lanes(Ev)
        if phase < 3:
            acc += mn
            continue
        n = step.survivors(Ev, len(cvy), mn, CUT / inv_T, surv, dE)
        if phase < 4:
            acc += n
            continue
        nb = (n + 3) // 4
        step.weights(dE, inv_T, 4 * nb, wt, exp_bits, exp_scale)
        if phase < 5:
            continue
        total, sg, ss, sc = step.sums(wt, surv, Eg, Ec, cvx, cvy, pvx[s], pvy[s], nb, block_sums)
        if phase < 6:
            acc += total
            continue
        acc += step.draw(wt, block_sums, nb, n, u[s] * total)
    return acc


PHASES = ["energies and terms (table window)", "minimum", "survivors (cut)", "weights (exp)", "sums", "draw"]


def _states(world: str, experiment: str, episodes: int):
    exp = config.load_experiment(experiment)
    scene = Scene.build(config.load_world(world), exp)
    runner = fast.make_runner(scene)
    st = LearnerState.start(exp)
    u = st.rng.random((episodes, scene.max_steps))
    out = EpisodeBatch.empty(episodes, scene.max_steps)
    b0 = st.b.copy()
    runner(scene, exp, st, u, out)
    rb, cand = runner.robots, runner.candidates
    nv, ny, s = cand.nv, int(rb.ny[0]), runner.step
    base, dgr, pvx, pvy, us = [], [], [], [], []
    for e in range(out.n):
        for t in range(int(out.steps[e])):
            x, y = out.positions[e, t]
            ix = int(round((x - scene.start[0]) / s)) + int(rb.start_ix[0])
            iy = int(round((y - scene.start[1]) / s)) + int(rb.start_iy[0])
            if not (nv <= ix < rb.nx[0] - nv and nv <= iy < ny - nv):
                continue  # off-table windows are rare (b3 <= 0 only) and take the slow path
            base.append((ix - nv) * ny + iy)
            dgr.append(rb.goal_dist[ix * ny + iy])
            pv = out.velocities[e, t - 1] if t > 0 else scene.v0
            pvx.append(pv[0])
            pvy.append(pv[1])
            us.append(u[e, t])
    arr = dict(base=np.array(base, np.int64), dgr=np.array(dgr), pvx=np.array(pvx), pvy=np.array(pvy),
               u=np.array(us))  # fmt: skip
    return exp, scene, runner, b0, u, arr


def _least(f, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        c0 = time.thread_time()
        f()
        best = min(best, time.thread_time() - c0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default=str(ROOT / "worlds" / "fig1.yaml"))
    ap.add_argument("--experiment", default=str(ROOT / "experiments" / "paper.yaml"))
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=9)
    a = ap.parse_args()
    exp, scene, runner, b0, u, s = _states(a.world, a.experiment, a.episodes)
    rb, cand = runner.robots, runner.candidates
    K, n = len(cand.vx), len(s["base"])
    inv_T = 1.0 / float(exp.policy.temperature)
    b = np.asarray(b0, float).ravel()[:3].copy()
    wk = Work.empty(K)
    ny = int(rb.ny[0])
    Ev, w = np.full(len(wk.Ev), np.inf), np.zeros(K + 4)

    sub = slice(None, None, 4)  # every 4th state: the survivors' d of all of them take memory
    fs = {k: v[sub] for k, v in s.items()}
    d_list = []
    for q in range(len(fs["base"])):
        _pieces(rb.goal_dist, rb.E_clsn, ny, fs["base"][q : q + 1], fs["dgr"][q : q + 1], fs["pvx"][q : q + 1],
                fs["pvy"][q : q + 1], b, cand.col_vx, cand.col_h, cand.col_k0, cand.vx, cand.vy, inv_T, fs["u"], wk,
                3)  # fmt: skip
        Ev = wk.Ev[:K]
        dq = Ev - Ev.min()
        d_list.append(dq[dq <= CUT / inv_T])
    d_off = np.concatenate([[0], np.cumsum([len(x) for x in d_list])]).astype(np.int64)
    d_all = np.concatenate(d_list + [np.zeros(4)])
    wbits = np.zeros(K + 4, np.int64)
    n_floor = len(fs["base"])

    def run_floor():
        floor(rb.goal_dist, rb.E_clsn, ny, fs["base"], fs["dgr"], fs["pvx"], fs["pvy"], b, cand.col_vx, cand.col_h, cand.col_k0,
              cand.vy, inv_T, fs["u"], d_off, d_all, Ev, w, wbits)  # fmt: skip

    def run_phase(ph):
        return lambda: _pieces(rb.goal_dist, rb.E_clsn, ny, s["base"], s["dgr"], s["pvx"], s["pvy"], b, cand.col_vx, cand.col_h,
                               cand.col_k0, cand.vx, cand.vy, inv_T, s["u"], wk, ph)  # fmt: skip

    out = EpisodeBatch.empty(a.episodes, scene.max_steps)

    def run_loop():
        runner(scene, exp, LearnerState.start(exp), u, out)

    run_floor()
    for ph in range(1, 1 + len(PHASES)):
        run_phase(ph)()
    run_loop()
    per = 1e9 / (n * K)
    cum = [_least(run_phase(ph), a.repeats) * per for ph in range(1, 1 + len(PHASES))]
    loop_steps = int(out.steps[: out.n].sum())
    loop = _least(run_loop, a.repeats) * 1e9 / (loop_steps * K)
    fl = _least(run_floor, a.repeats) * 1e9 / (n_floor * K)
    parts = {name: c - (cum[i - 1] if i else 0.0) for i, (name, c) in enumerate(zip(PHASES, cum, strict=True))}
    parts["rest of the loop (segment test, eligibility, update, record)"] = loop - cum[-1]
    res = {"K": K, "states": n, "loop_ns": loop, "floor_ns": fl, "phases_ns": parts, "load": os.getloadavg()[0]}
    print(json.dumps(res))
    print(f"\nK = {K}, {n} steps; ns CPU per candidate per step (least of {a.repeats}), load {res['load']:.2f}")
    for name, v in parts.items():
        print(f"  {name:<62} {v:6.3f}")
    print(f"  {'the loop (fast.make_runner)':<62} {loop:6.3f}")
    print(f"  {'the floor':<62} {fl:6.3f}   loop - floor {loop - fl:.3f} ns, loop / floor {loop / fl:.2f}")


if __name__ == "__main__":
    main()
