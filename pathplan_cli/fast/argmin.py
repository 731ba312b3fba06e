"""The compiled deterministic rollout: the argmin path of :func:`pathplan_cli.core.episode.rollout`
with ``uniforms=None`` (the paper's Figs. 5-6, the limit ``T -> 0``), one episode per weight vector.

At every step ``v_t`` is the first minimiser of ``E_v`` in candidate order (``policy.argmin``,
docs/model.md section 4). ``E_v`` is formed by the same pieces as the stochastic kernel
(:func:`pathplan_cli.fast.step.energy_window` / :func:`~pathplan_cli.fast.step.terms_slow`), in the
order of ``objective.energy``, without fast-math or FMA, so it is the reference's ``E_v`` bit for
bit; its minimum (:func:`~pathplan_cli.fast.step.min_lanes`) is exact and the first index equal to it
is ``np.argmin``'s. The collision test, the clearance and the reward are the stochastic
kernel's. Nothing learns, and no eligibility or ``pi`` is computed (the reference evaluates them
at ``T`` for ``plan --steps``; a search needs only the path): an :class:`EpisodeBatch` filled by
:func:`argmin_chunk` holds NaN in ``eligibility``. Used by ``ChunkRunner.deterministic``; tested
step for step against ``learn.evaluate.deterministic`` in ``tests/test_fast_argmin.py``.
"""

from __future__ import annotations

import math

from numba import njit

from pathplan_cli.fast.chunk import reward
from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.step import dist_at, energy_window, lookup, min_lanes, terms_slow


@njit(cache=True, nogil=True)
def first_min(Ev, K, m):
    """The first ``k < K`` with ``Ev[k] == m`` (``np.argmin`` when ``m = min Ev``); -1 if none
    (``m`` not finite: ``E_v`` overflowed), and -1 too if any ``Ev[k]`` is NaN."""
    bad = 0.0
    for k in range(K):
        bad += Ev[k] * 0.0  # NaN if any E_v is inf or NaN
    if bad != 0.0 or not math.isfinite(m):
        return -1
    for k in range(K):
        if Ev[k] == m:
            return k
    return -1


@njit(cache=True, nogil=True)
def argmin_chunk(tab, cand, world, rp, weights, out, wk):
    """One deterministic episode per row of ``weights`` (n, 3), global weights, into ``out``
    (Outputs, rows ``0..n-1``). Returns the number of episodes whose ``E_v`` was not finite at
    some step (their rows stop there; the caller refuses such weights)."""
    K = cand.vx.shape[0]
    cvx, cvy, cix, ciy, nv = cand.vx, cand.vy, cand.ix, cand.iy, cand.nv
    col_vx, col_h, col_k0 = cand.col_vx, cand.col_h, cand.col_k0
    dg_tab, ec_tab, dist_tab, nx, ny = tab.dg, tab.ec, tab.dist, tab.nx, tab.ny
    W, H, rho, poly_x, poly_y, poly_off, circles = world[:7]
    gx, gy, D_clsn, goal_radius, max_steps = (
        world.goal_x,
        world.goal_y,
        world.D_clsn,
        world.goal_radius,
        world.max_steps,
    )
    Eg, Es, Ec, Ev = wk.Eg, wk.Es, wk.Ec, wk.Ev
    o_pos, o_vel, o_coll = out.positions, out.velocities, out.collided
    failed = 0
    for e in range(weights.shape[0]):
        b0, b1, b2 = weights[e, 0], weights[e, 1], weights[e, 2]
        out.index[e] = e
        for k in range(3):
            out.b_before[e, k] = weights[e, k]
            out.b_after[e, k] = weights[e, k]
            out.eligibility[e, k] = math.nan
        rx, ry = world.start_x, world.start_y
        ix, iy = tab.sx, tab.sy
        pvx, pvy = world.v0_x, world.v0_y
        o_pos[e, 0, 0] = rx
        o_pos[e, 0, 1] = ry
        dgr, _ = lookup(dg_tab, ec_tab, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn)
        clearance = world.dist_start
        arrived = dgr <= goal_radius
        t = 0
        for q in range(max_steps):
            o_coll[e, q] = False
        while not arrived and t < max_steps:
            base = (ix - nv) * ny + iy
            if nv <= ix < nx - nv and nv <= iy < ny - nv:
                energy_window(dg_tab, ec_tab, ny, base, dgr, pvx, pvy, b0, b1, b2, col_vx, col_h, col_k0, cvy, Ev)
            else:
                terms_slow(dg_tab, ec_tab, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn, dgr, pvx, pvy, b0, b1, b2,
                           cix, ciy, cvx, cvy, Eg, Es, Ec, Ev)  # fmt: skip
            i = first_min(Ev, K, min_lanes(Ev))  # policy.argmin: the first minimiser
            if i < 0:
                failed += 1
                break
            vx = cvx[i]
            vy = cvy[i]
            nrx = rx + vx
            nry = ry + vy
            ixn = ix + cix[i]
            iyn = iy + ciy[i]
            # the stochastic kernel's Lipschitz skip of the segment test (pathplan_cli.fast.chunk)
            bound = min(dist_at(dist_tab, nx, ny, ix, iy), dist_at(dist_tab, nx, ny, ixn, iyn))
            bound -= 0.5 * math.sqrt(vx * vx + vy * vy) + 1e-9 * (1.0 + bound)
            if not (bound > clearance and bound > 0.0):
                seg = segment_clearance(rx, ry, nrx, nry, W, H, rho, poly_x, poly_y, poly_off, circles)
                clearance = min(clearance, seg)
                if seg <= 0.0:
                    o_coll[e, t] = True
            o_vel[e, t, 0] = vx
            o_vel[e, t, 1] = vy
            t += 1
            o_pos[e, t, 0] = nrx
            o_pos[e, t, 1] = nry
            rx, ry = nrx, nry
            ix, iy = ixn, iyn
            pvx, pvy = vx, vy
            dgr, _ = lookup(dg_tab, ec_tab, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn)
            arrived = dgr <= goal_radius
        R, r_time, r_dist = reward(rp, t, arrived, clearance)
        out.steps[e] = t
        out.arrived[e] = arrived
        out.min_clearance[e] = clearance
        out.R[e] = R
        out.R_time[e] = r_time
        out.R_dist[e] = r_dist
    return failed
