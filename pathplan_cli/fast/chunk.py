"""The compiled chunk of learning episodes, mirroring :func:`pathplan_cli.learn.reinforce.reference_chunk`.

One ``@njit(cache=True, nogil=True)`` kernel, :func:`learn_chunk`, runs the
reference's phases for every episode - rollout -> reward -> eligibility ->
update -> record - with the same names:

* the rollout is :func:`pathplan_cli.core.episode.rollout` (one step by the
  pieces of :mod:`pathplan_cli.fast.step`, Eq. 1-7), written out in the episode
  loop; it sums the eligibility ``sum_t e_k(t)`` of Eq. (14)-(15) on the way,
  as the reference does;
* :func:`reward` is :func:`pathplan_cli.core.reward.episode_reward` (Sect. 4.1);
* :func:`update` is :func:`pathplan_cli.learn.reinforce.apply_update` (Eq. 16 and
  its batch, baseline and clipping variants);
* the record fills the :class:`~pathplan_cli.core.records.EpisodeBatch` row.

Deviations from the reference: those of :mod:`pathplan_cli.fast.step` and
:mod:`pathplan_cli.fast.geometry` (rounding), ``<E_k> = (sum_v w E_k) / sum_v w``
instead of ``(w / sum w) @ E`` (BLAS), and the segment check is skipped when
the Lipschitz bound ``min(Dist(r), Dist(r')) - |v|/2`` proves the step can
neither collide nor lower ``d_min`` (that skip changes no result). So weights,
eligibilities and ``b`` agree with the reference to ~1e-14 relative, rewards
and clearances to ~1e-15, and a sampled action can differ only when
``u * total`` falls within ~1e-15 relative of a cumulative-weight boundary;
trajectories, collisions and arrivals agree exactly in the tests
(``tests/test_kernels.py``, with a thin-obstacle world).
"""

from __future__ import annotations

import math

from numba import njit

from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.step import (
    EXP_CUT,
    dist_at,
    draw,
    energy_window,
    lookup,
    min_lanes,
    sums,
    survivor_terms,
    survivors,
    terms_slow,
    weights,
)


@njit(cache=True, nogil=True)
def cell_1d(x, side, n):
    """:func:`pathplan_cli.core.field.cell_1d`: ``floor(x * n / side)`` clamped to ``[0, n - 1]``."""
    i = int(math.floor(x * n / side))
    return min(max(i, 0), n - 1)


@njit(cache=True, nogil=True)
def achievement(x, alpha, beta, gamma, delta):
    """Scalar :func:`pathplan_cli.core.reward.achievement`."""
    if x < alpha:
        return 0.0
    if x < beta:
        return 10.0 * (x - alpha) / (beta - alpha)
    if x <= gamma:
        return 10.0
    if x < delta:
        return 10.0 * (delta - x) / (delta - gamma)
    return 0.0


@njit(cache=True, nogil=True)
def reward(rp, steps, arrived, clearance):
    """``(R, R_time, R_dist)`` of :func:`pathplan_cli.core.reward.episode_reward` (Sect. 4.1)."""
    r_time = achievement(float(steps), rp.time_alpha, rp.time_beta, rp.time_gamma, rp.time_delta) if arrived else 0.0
    r_dist = achievement(clearance, rp.dist_alpha, rp.dist_beta, rp.dist_gamma, rp.dist_delta)
    return rp.c1 * r_time + rp.c2 * r_dist, r_time, r_dist


@njit(cache=True, nogil=True)
def update(lp, b, grad, ce, episode, baseline, R, el0, el1, el2):
    """:func:`pathplan_cli.learn.reinforce.apply_update`: accumulate ``(R - Rbar) e``, Eq. (16) at the
    end of a batch; mutates ``b, grad`` (C, 3), returns the new ``(episode, baseline)``.
    One cell: ``e = (el0, el1, el2)``; more: ``e = ce`` (C, 3), per cell."""
    adv = R
    if lp.baseline > 0:
        adv = R - baseline
        rate = max(1.0 / (episode + 1), 1.0 / lp.baseline)
        baseline += rate * (R - baseline)
    C = b.shape[0]
    if C == 1:
        grad[0, 0] += adv * el0
        grad[0, 1] += adv * el1
        grad[0, 2] += adv * el2
    else:
        for c in range(C):
            for k in range(3):
                grad[c, k] += adv * ce[c, k]
    episode += 1
    if episode % lp.batch == 0:
        for c in range(C):
            for k in range(3):
                b[c, k] += lp.epsilon * grad[c, k]  # Eq. (16)
                grad[c, k] = 0.0
                if lp.clip:
                    b[c, k] = max(b[c, k], 0.0)
    return episode, baseline


@njit(cache=True, nogil=True)
def learn_chunk(tab, cand, world, rp, lp, state, uniforms, out, wk, cells):
    """Run ``len(uniforms)`` episodes of :func:`pathplan_cli.learn.reinforce.reference_chunk`.

    Arguments are the named tuples of :mod:`pathplan_cli.fast.structs`: ``tab``
    Tables, ``cand`` Candidates, ``world`` World, ``rp`` RewardParams, ``lp``
    Learning, ``state`` State (mutated; ``b, grad`` (C, 3), a row per weight-field
    cell), ``out`` Outputs, ``wk`` Work, ``cells`` Cells (the field's layout);
    ``uniforms`` (n, max_steps) the chunk's randomness. With more than one cell
    the robot uses its cell's weights and ``cells.elig`` sums ``e_k(c)`` per cell.

    The structures are unpacked once per chunk and the rollout is written out
    in the episode loop: unpacking them per episode (a ``rollout`` function
    taking them) costs an atomic incref and decref per array each episode,
    ~1.5% of fig1's time.
    """
    K = cand.vx.shape[0]
    cvx, cvy, cix, ciy, off, nv = cand.vx, cand.vy, cand.ix, cand.iy, cand.off, cand.nv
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
    Eg, Es, Ec, Ev, ks, cg, cs, cc, d, w, blk, wbits, wscale = wk
    o_pos, o_vel, o_coll = out.positions, out.velocities, out.collided
    T = lp.T
    dcut = EXP_CUT * T
    inv_T = 1.0 / T
    b, grad = state.b, state.grad
    C, fnx, fny, c0, ce = b.shape[0], cells.nx, cells.ny, cells.start, cells.elig
    episode = int(state.counters[0])
    baseline = state.counters[1]
    for e in range(uniforms.shape[0]):
        out.index[e] = episode
        for k in range(3):
            out.b_before[e, k] = b[c0, k]
        b0, b1, b2 = b[0, 0], b[0, 1], b[0, 2]
        if C > 1:
            for c in range(C):
                for k in range(3):
                    ce[c, k] = 0.0
        c = 0
        # rollout (pathplan_cli.core.episode.rollout), with the eligibility sums e_k = sum_t e_k(t), Eq. (14)
        rx, ry = world.start_x, world.start_y
        ix, iy = tab.sx, tab.sy
        pvx, pvy = world.v0_x, world.v0_y
        o_pos[e, 0, 0] = rx
        o_pos[e, 0, 1] = ry
        dgr, _ = lookup(dg_tab, ec_tab, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn)
        clearance = world.dist_start  # Dist(r_0), from geometry.dist
        el0 = 0.0
        el1 = 0.0
        el2 = 0.0
        arrived = dgr <= goal_radius
        t = 0
        for q in range(max_steps):
            o_coll[e, q] = False
        while not arrived and t < max_steps:
            if C > 1:  # the weights of the robot's cell, b(r_t) (Sect. 4.3)
                c = cell_1d(rx, W, fnx) * fny + cell_1d(ry, H, fny)
                b0, b1, b2 = b[c, 0], b[c, 1], b[c, 2]
            # E_v of all candidates (Eq. 1-5), the survivors, their weights (Eq. 7), the draw
            fast = nv <= ix < nx - nv and nv <= iy < ny - nv
            base = (ix - nv) * ny + iy
            if fast:
                energy_window(dg_tab, ec_tab, ny, base, dgr, pvx, pvy, b0, b1, b2, col_vx, col_h, col_k0, cvy, Ev)
            else:
                terms_slow(dg_tab, ec_tab, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn, dgr, pvx, pvy, b0, b1, b2,
                           cix, ciy, cvx, cvy, Eg, Es, Ec, Ev)  # fmt: skip
            m = min_lanes(Ev)
            n = survivors(Ev, K, m, dcut, ks, d)
            survivor_terms(ks, n, fast, dg_tab, ec_tab, base, off, dgr, pvx, pvy, cvx, cvy, Eg, Es, Ec,
                           cg, cs, cc, d)  # fmt: skip
            nb = (n + 3) // 4
            weights(d, inv_T, 4 * nb, w, wbits, wscale)  # Eq. (7), unnormalised
            total, sg, ss, sc = sums(w, cg, cs, cc, nb, blk)
            j = draw(w, blk, nb, n, uniforms[e, t] * total)
            i = ks[j]
            # eligibility, Eq. (14)-(15)
            e0 = -(cg[j] - sg / total) / T
            e1 = -(cs[j] - ss / total) / T
            e2 = -(cc[j] - sc / total) / T
            el0 += e0
            el1 += e1
            el2 += e2
            if C > 1:
                ce[c, 0] += e0
                ce[c, 1] += e1
                ce[c, 2] += e2
            vx = cvx[i]
            vy = cvy[i]
            nrx = rx + vx
            nry = ry + vy
            # Dist is 1-Lipschitz, so the segment's clearance is at least
            # min(Dist(r), Dist(r')) - |v|/2: when that already exceeds the path's
            # clearance so far, the segment can neither collide nor lower d_min.
            ixn = ix + cix[i]
            iyn = iy + ciy[i]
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
        # reward
        R, r_time, r_dist = reward(rp, t, arrived, clearance)
        # update
        episode, baseline = update(lp, b, grad, ce, episode, baseline, R, el0, el1, el2)
        # record
        out.steps[e] = t
        out.arrived[e] = arrived
        out.min_clearance[e] = clearance
        out.R[e] = R
        out.R_time[e] = r_time
        out.R_dist[e] = r_dist
        out.eligibility[e, 0] = el0
        out.eligibility[e, 1] = el1
        out.eligibility[e, 2] = el2
        for k in range(3):
            out.b_after[e, k] = b[c0, k]
    state.counters[0] = episode
    state.counters[1] = baseline
