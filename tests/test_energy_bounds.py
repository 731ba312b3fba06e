"""The skipping of candidates by bounds (fast.bounds) against the full evaluation of all K.

On random states (lattice points, previous velocities on and off the lattice) and weights
(positive, negative and zero, interaction columns on or off): every candidate the bounds skip
has ``E_v > min E_v + EXP_CUT * T`` by the full evaluation, and the minimum, the survivors and
their ``E_v - min`` are the full evaluation's, bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pathplan_cli import config, fast
from pathplan_cli.core.objective import Scene
from pathplan_cli.fast import step
from pathplan_cli.fast.bounds import (
    MARGIN,
    block_bounds,
    energy_at,
    evaluate_runs,
    least_block,
    min_runs,
    survivors_runs,
)
from pathplan_cli.fast.structs import Work

REPO = Path(__file__).resolve().parent.parent
L_RR, D_RR = 5.0, 1e5


def _weight(rng) -> float:
    kind = rng.integers(3)
    return 0.0 if kind == 0 else float((-1.0) ** kind * 10 ** rng.uniform(-2, 2))


def _full(rb, c, base, dgr, pv, b, Erep, Eatt, has_rep, has_att, dcut):
    """E_v of all K, its minimum and the survivors, as the loop finds them without bounds."""
    K = len(c.vx)
    wk = Work.empty(K)
    ny = int(rb.ny[0])
    step.energy_window(rb.goal_dist, rb.E_clsn, ny, base, dgr, pv[0], pv[1], b[0], b[1], b[2], c.col_vx, c.col_h,
                       c.col_k0, c.vy, wk.Eg, wk.Ec, wk.Ev)  # fmt: skip
    for k in range(K):
        if has_rep:
            wk.Ev[k] = wk.Ev[k] + Erep[k] * b[3]
        if has_att:
            wk.Ev[k] = wk.Ev[k] + Eatt[k] * b[4]
    mn = step.min_lanes(wk.Ev)
    n = step.survivors(wk.Ev, K, mn, dcut, wk.surv, wk.dE)
    return wk.Ev[:K].copy(), mn, n, wk.surv[: n + 4].copy(), wk.dE[: n + 4].copy()


@pytest.mark.parametrize("world", ["fig1", "u_trap"])
def test_skipped_candidates_cannot_survive(world):
    exp = config.load_experiment(REPO / "experiments" / "paper.yaml")
    scene = Scene.build(config.load_world(REPO / "worlds" / f"{world}.yaml"), exp)
    runner = fast.make_runner(scene)
    c, rb = runner.candidates, runner.robots
    K, nv, s = len(c.vx), c.nv, runner.step
    nx, ny = int(rb.nx[0]), int(rb.ny[0])
    rep_lo, rep_hi = min(D_RR, -L_RR * L_RR), max(D_RR, 0.0)
    rng = np.random.default_rng(21)
    skipped = evaluated = 0
    for _ in range(300):
        ix, iy = int(rng.integers(nv, nx - nv)), int(rng.integers(nv, ny - nv))
        rx = scene.start[0] + (ix - int(rb.start_ix[0])) * s
        ry = scene.start[1] + (iy - int(rb.start_iy[0])) * s
        base = (ix - nv) * ny + iy
        dgr = float(rb.goal_dist[ix * ny + iy])
        k = int(rng.integers(K))
        pv = (c.vx[k], c.vy[k]) if rng.random() < 0.7 else tuple(rng.uniform(-1.5, 1.5, 2) * c.v_max)
        b = [_weight(rng) for _ in range(5)]
        T = float(10 ** rng.uniform(-1, 1.5))
        dcut = step.EXP_CUT * T
        has_rep, has_att = bool(rng.random() < 0.4), bool(rng.random() < 0.3)
        gap = rng.uniform(-2, 2 * L_RR, K)
        Erep = np.where(gap <= 0, D_RR, -(np.minimum(gap, L_RR) ** 2)) if has_rep else np.zeros(K)
        Erep = np.concatenate([Erep, np.zeros(len(Work.empty(K).Erep) - K)])
        Eatt = np.concatenate([rng.exponential(50.0, K) if has_att else np.zeros(K), np.zeros(len(Erep) - K)])
        Ev, mn, n, surv, dE = _full(rb, c, base, dgr, pv, b, Erep, Eatt, has_rep, has_att, dcut)

        wk = Work.empty(K)
        ux, uy = scene.goal[0] - rx, scene.goal[1] - ry
        ec_lo, ec_hi = float(rb.E_clsn.min()), float(rb.E_clsn.max())
        rest = min(b[2] * ec_lo, b[2] * ec_hi)  # the least b E of the terms bounded over the table
        if has_rep:
            rest += min(b[3] * rep_lo, b[3] * rep_hi)
        if has_att and b[4] < 0:
            rest = -np.inf
        block_bounds(c.blk_vx, c.blk_ya, c.blk_yb, ux, uy, dgr, pv[0], pv[1], b[0], b[1], rest, wk.bound)
        for q in range(len(c.blk_j)):  # each block's bound is below each of its candidates' E_v
            k0 = c.col_k0[c.blk_c[q]] + c.blk_j[q]
            assert wk.bound[q] <= Ev[k0 : k0 + c.blk_n[q]].min() + 1e-9 * (1 + np.abs(Ev).max())
        args = (Erep, b[3], has_rep, Eatt, b[4], has_att)
        mup = energy_at(rb.goal_dist, rb.E_clsn, ny, base, c.col_vx, c.col_h, c.col_k0, c.vy, s, nv, pv[0], pv[1],
                        dgr, pv[0], pv[1], b[0], b[1], b[2], *args)  # fmt: skip
        if not np.isfinite(mup):
            mup = least_block(rb.goal_dist, rb.E_clsn, ny, base, c.col_vx, c.col_h, c.col_k0, c.vy, c.blk_c, c.blk_j,
                              c.blk_n, dgr, pv[0], pv[1], b[0], b[1], b[2], wk.bound, *args)  # fmt: skip
        assert mup >= mn
        mag = abs(b[0]) * (dgr + c.v_max + abs(ux) + abs(uy) + abs(rx) + abs(ry)) ** 2
        mag += abs(b[1]) * (c.v_max + abs(pv[0]) + abs(pv[1])) ** 2 + abs(b[2]) * max(-ec_lo, ec_hi) + dcut
        mag += abs(b[3]) * D_RR if has_rep else 0.0
        thr = mup + dcut + MARGIN * (mag + abs(mup))  # the loop's threshold
        nr = evaluate_runs(rb.goal_dist, rb.E_clsn, ny, base, c.col_vx, c.col_h, c.col_k0, c.vy, c.col_q0, c.blk_j,
                           c.blk_n, dgr, pv[0], pv[1], b[0], b[1], b[2], wk.bound, thr, *args, wk.Eg, wk.Ec, wk.Ev,
                           wk.run_k, wk.run_n)  # fmt: skip
        mb = min_runs(wk.Ev, wk.run_k, wk.run_n, nr)
        nb = survivors_runs(wk.run_k, wk.run_n, nr, wk.Ev, mb, dcut, wk.surv, wk.dE)
        done = np.zeros(K, bool)
        for r in range(nr):
            done[wk.run_k[r] : wk.run_k[r] + wk.run_n[r]] = True
        assert np.all(Ev[~done] - mn > dcut), "a skipped candidate survives the full evaluation's cut"
        assert mb == mn and nb == n
        assert np.array_equal(wk.surv[: n + 4], surv) and np.array_equal(wk.dE[: n + 4], dE)
        assert np.array_equal(wk.Ev[:K][done], Ev[done])
        skipped += int((~done).sum())
        evaluated += int(done.sum())
    assert skipped > 0.1 * (skipped + evaluated)  # the bounds do skip candidates
