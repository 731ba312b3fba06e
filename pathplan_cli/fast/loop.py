"""The compiled loop over episodes of R >= 1 robots, mirroring :func:`pathplan_cli.learn.reinforce.reference_chunk`.

One kernel, :func:`episodes`, runs the reference's phases for every episode - rollout
-> reward -> eligibility -> update -> record - over one parameter structure
(:class:`~pathplan_cli.fast.structs.Model`):

* the rollout is :func:`pathplan_cli.core.team.team_rollout`: at step ``t`` every robot
  that has not arrived chooses against the others' positions at ``t`` (choose: the pieces
  of :mod:`pathplan_cli.fast.step`, Eq. 1-7 and the interaction columns), then all move at
  once (move) and robot-robot contacts are the closest approach of two linearly moving
  centres (contacts); it sums each robot's eligibility ``sum_t e_k(t)`` (Eq. 14-15) on the way;
* then every robot's reward (:func:`pathplan_cli.fast.learning.reward`, Sect. 4.1), the
  team's (mean, worst or goal), the update (:func:`pathplan_cli.fast.learning.update`, Eq. 16)
  and the record.

The deterministic argmin (the paper's Figs. 5-6) is a mode of the same loop: given
``fixed`` weights, one episode per row, every robot takes the first minimiser of
``E_v`` (``policy.argmin``), nothing learns and the eligibility is NaN.

Deviations from the reference: those of :mod:`pathplan_cli.fast.step` and
:mod:`pathplan_cli.fast.geometry` (rounding), ``<E_k> = (sum_v w E_k) / sum_v w``
instead of ``(w / sum w) @ E``, and the segment check is skipped when the Lipschitz
bound ``min(Dist(r), Dist(r')) - |v|/2`` proves the step can neither collide nor lower
``d_min`` (that skip changes no result). When learning on the table, ``E_v`` is computed only for the
candidates that lower bounds do not prove to lie beyond the cut (:mod:`pathplan_cli.fast.bounds`; that
skip changes no result either). Weights and eligibilities agree with the
reference within the tests' 1e-9 relative, and a sampled action can differ only when
``u * total`` falls within rounding of a cumulative-weight boundary; trajectories,
collisions and arrivals agree exactly in the tests (``tests/test_kernels.py``,
``tests/test_team_kernel.py``).

The phases are written out in one function, the structures unpacked once per chunk: as
functions taking the structures (inlined or not), every array taken out of a structure costs
an atomic incref and decref per robot step; that made the loop 1.5x slower on fig1
(``benchmarks/bench_kernel_cpu.py``). The pieces that take arrays as arguments (borrowed,
no reference counting) stay functions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pathplan_cli.fast.bounds import (
    MARGIN,
    block_bounds,
    energy_at,
    evaluate_runs,
    least_block,
    min_runs,
    passing,
    survivors_runs,
)
from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.learning import reward, update, weight_row
from pathplan_cli.fast.step import (
    EXP_CUT,
    dist_at,
    draw,
    e_smth,
    energy_window,
    first_min,
    interaction,
    lookup,
    min_lanes,
    seg_distance,
    sums,
    survivors,
    terms_slow,
    weights,
)
from pathplan_cli.fast.structs import GOAL, WORST


@njit(cache=True, nogil=True)
def episodes(model, state, uniforms, fixed, out, work):
    """Run the chunk's episodes into ``out`` (rows ``0..n-1``); returns how many stopped because
    ``E_v`` was not finite (argmin mode only: the caller refuses such weights).

    Learning (``fixed`` empty): ``len(uniforms)`` episodes at the learner's weights ``state.b``
    (mutated, with ``state.grad`` and ``state.counters``), robot ``i`` at step ``t`` drawing with
    ``uniforms[e, t * R + i]``. Argmin mode: one deterministic episode per row of ``fixed``
    (n, rows, terms), nothing learned. ``work`` is scratch (Work)."""
    # the structures, unpacked once (see the module docstring)
    selector, reward_params, learning = model.selector, model.reward, model.learning
    robots, cand, arena = model.robots, model.cand, model.arena
    dg, ec, dist, tb, tnx, tny = robots.goal_dist, robots.E_clsn, robots.dist, robots.table_start, robots.nx, robots.ny
    start, goal, v0, goal_radius, rho, dist_start = (
        robots.start,
        robots.goal,
        robots.v0,
        robots.goal_radius,
        robots.rho,
        robots.dist_start,
    )
    cvx, cvy, cix, ciy, nv = cand.vx, cand.vy, cand.ix, cand.iy, cand.nv
    col_vx, col_h, col_k0 = cand.col_vx, cand.col_h, cand.col_k0
    col_q0, blk_c, blk_j, blk_n = cand.col_q0, cand.blk_c, cand.blk_j, cand.blk_n
    blk_vx, blk_ya, blk_yb = cand.blk_vx, cand.blk_ya, cand.blk_yb
    ec_lo, ec_hi, v_max, step = robots.ec_lo, robots.ec_hi, cand.v_max, cand.step
    W, H, poly_x, poly_y, poly_off, circles = (
        arena.W,
        arena.H,
        arena.poly_x,
        arena.poly_y,
        arena.poly_off,
        arena.circles,
    )
    S, D_clsn, inter, how = arena.max_steps, arena.D_clsn, arena.inter, arena.team_reward  # how: TEAM_REWARDS
    Eg, Ec, Ev, surv, dE, wt, block_sums, exp_bits, exp_scale, Erep, Eatt, lbound, run_k, run_n = work
    pos, vel, coll, r_pos, r_vel, r_coll = (
        out.positions,
        out.velocities,
        out.collided,
        out.robot_positions,
        out.robot_velocities,
        out.robot_collided,
    )
    pair_coll = out.pair_collided
    counters = state.counters
    R, K, nt = len(tnx), cvx.shape[0], state.b.shape[1]
    has_rep, has_att = inter[0] > 0, inter[3] > 0
    L_rr, D_rr = inter[1], inter[2]
    rep_lo, rep_hi = min(D_rr, -L_rr * L_rr), max(D_rr, 0.0)  # E_rep: D_rr, or -min(gap, L_rr)^2
    per_cell = selector.nx * selector.ny > 1  # a step field: each weight row's eligibility summed per cell
    # the robots' state (allocated here, not passed in: the compiler then knows no output aliases it):
    # position r, its position p at the step's start, previous velocity, lattice point, goal distance,
    # clearance to obstacles and to other robots, arrival, moving this step, choice, steps taken,
    # eligibility per robot (el) and per weight row of a step field (ce), their sum (tot), rewards (Rs)
    rx, ry, px, py, pvx, pvy = np.zeros(R), np.zeros(R), np.zeros(R), np.zeros(R), np.zeros(R), np.zeros(R)
    qx, qy = np.zeros(R), np.zeros(R)  # the step each robot is predicted to take: its last velocity, 0 once arrived
    lx, ly, dgr, clear, rclear = np.zeros(R, np.int64), np.zeros(R, np.int64), np.zeros(R), np.zeros(R), np.zeros(R)
    arrived, active = np.zeros(R, np.bool_), np.zeros(R, np.bool_)
    chosen, steps = np.zeros(R, np.int64), np.zeros(R, np.int64)
    el, ce, tot, Rs = (
        np.zeros((R, nt)),
        np.zeros((state.b.shape[0] if per_cell else 1, nt)),
        np.zeros((1, nt)),
        np.zeros((R, 3)),
    )
    T = learning.T
    dcut = EXP_CUT * T
    inv_T = 1.0 / T
    fixed_mode = fixed.shape[0] > 0
    c0 = weight_row(selector, 0, start[0, 0], start[0, 1])  # the record's weights: robot 0's at its start
    failed = 0
    for e in range(fixed.shape[0] if fixed_mode else uniforms.shape[0]):
        b = fixed[e] if fixed_mode else state.b
        # begin: the record's header, every robot at its start
        out.index[e] = e if fixed_mode else int(counters[0])
        for k in range(nt):
            out.b_before[e, k] = b[c0, k]
        for q in range(S):
            coll[e, q] = False
        for i in range(R):
            rx[i], ry[i] = start[i, 0], start[i, 1]
            pvx[i], pvy[i] = v0[i, 0], v0[i, 1]
            lx[i], ly[i] = robots.start_ix[i], robots.start_iy[i]
            dgr[i], _ = lookup(
                dg, ec, tb[i], tnx[i], tny[i], lx[i], ly[i], rx[i], ry[i], goal[i, 0], goal[i, 1], D_clsn
            )
            clear[i] = dist_start[i]
            rclear[i] = np.inf
            arrived[i] = dgr[i] <= goal_radius[i]
            steps[i] = 0
            for k in range(nt):
                el[i, k] = 0.0
            r_pos[e, i, 0, 0] = rx[i]
            r_pos[e, i, 0, 1] = ry[i]
            if R > 1:  # a robot alone: these are the episode's arrays, written as it moves
                for q in range(S):
                    r_coll[e, i, q] = False
                    r_vel[e, i, q, 0] = 0.0
                    r_vel[e, i, q, 1] = 0.0
        if per_cell:
            for r in range(ce.shape[0]):
                for k in range(nt):
                    ce[r, k] = 0.0
        for p in range(pair_coll.shape[1]):
            for q in range(S):
                pair_coll[e, p, q] = False
        mind = np.inf
        for i in range(R):
            for j in range(i + 1, R):
                dd = math.hypot(rx[i] - rx[j], ry[i] - ry[j])
                mind = min(mind, dd)
                gp = max(dd - rho[i] - rho[j], 0.0)
                rclear[i] = min(rclear[i], gp)
                rclear[j] = min(rclear[j], gp)
        t = 0
        stuck = False
        contact = False  # any robot-robot contact (the starts cannot touch)
        while t < S:
            n_active = 0
            for i in range(R):
                active[i] = not arrived[i]
                n_active += active[i]
                px[i] = rx[i]
                py[i] = ry[i]
                qx[i] = pvx[i] if active[i] else 0.0
                qy[i] = pvy[i] if active[i] else 0.0
            if n_active == 0:
                break
            for i in range(R):
                if not active[i]:
                    continue
                # choose: E_v (Eq. 1-5, then the interaction columns, in the order of objective.energy) of all K,
                # or of those the bounds keep, the argmin or the Boltzmann draw among the survivors (Eq. 7)
                q = weight_row(selector, i, rx[i], ry[i])  # b(r_t) of robot i (Sect. 4.3, section 13)
                b0, b1, b2 = b[q, 0], b[q, 1], b[q, 2]
                lo, nx, ny = tb[i], tnx[i], tny[i]
                ix, iy = lx[i], ly[i]
                fast = nv <= ix < nx - nv and nv <= iy < ny - nv
                base = lo + (ix - nv) * ny + iy
                brep = b[q, 3] if has_rep else 0.0
                batt = b[q, nt - 1] if has_att else 0.0
                if has_rep or has_att:
                    interaction(i, rx[i], ry[i], px, py, qx, qy, rho, inter, cand, Erep, Eatt)
                bounded = False
                if fast and not fixed_mode:  # only the blocks that may hold a survivor (fast.bounds)
                    ux, uy = goal[i, 0] - rx[i], goal[i, 1] - ry[i]
                    rest = b2 * ec_lo[i] if b2 >= 0.0 else b2 * ec_hi[i]  # the other terms' least b E over the table
                    mag = abs(b2) * max(abs(ec_lo[i]), abs(ec_hi[i]))  # and the terms' magnitudes, for the margin
                    if has_rep:
                        rest += brep * rep_lo if brep >= 0.0 else brep * rep_hi
                        mag += abs(brep) * max(abs(rep_lo), abs(rep_hi))
                    if has_att and batt < 0.0:
                        rest = -np.inf  # E_att has no upper bound: evaluate everything
                    block_bounds(blk_vx, blk_ya, blk_yb, ux, uy, dgr[i], pvx[i], pvy[i], b0, b1, rest, lbound)
                    gr = dgr[i] + v_max + abs(ux) + abs(uy) + abs(rx[i]) + abs(ry[i])
                    sv = v_max + abs(pvx[i]) + abs(pvy[i])
                    mag += abs(b0) * gr * gr + abs(b1) * sv * sv + dcut
                    # an upper bound of min E_v: E_v of v_prev where it is a candidate, else of the best-bounded block
                    mup = energy_at(dg, ec, ny, base, col_vx, col_h, col_k0, cvy, step, nv, pvx[i], pvy[i], dgr[i], pvx[i],
                                    pvy[i], b0, b1, b2, Erep, brep, has_rep, Eatt, batt, has_att)  # fmt: skip
                    if not math.isfinite(mup):
                        mup = least_block(dg, ec, ny, base, col_vx, col_h, col_k0, cvy, blk_c, blk_j, blk_n, dgr[i],
                                          pvx[i], pvy[i], b0, b1, b2, lbound, Erep, brep, has_rep, Eatt, batt,
                                          has_att)  # fmt: skip
                    thr = mup + dcut + MARGIN * (mag + abs(mup))
                    if not (math.isfinite(mup) and thr < np.inf):
                        thr = np.inf  # every block is evaluated
                    # when most blocks may hold a survivor, the full pass (its loops are faster) is cheaper
                    bounded = 4 * passing(lbound, len(blk_j), thr) <= 3 * len(blk_j)
                if bounded:
                    nr = evaluate_runs(dg, ec, ny, base, col_vx, col_h, col_k0, cvy, col_q0, blk_j, blk_n, dgr[i],
                                       pvx[i], pvy[i], b0, b1, b2, lbound, thr, Erep, brep, has_rep, Eatt, batt, has_att,
                                       Eg, Ec, Ev, run_k, run_n)  # fmt: skip
                    mn = min_runs(Ev, run_k, run_n, nr)
                    n = survivors_runs(run_k, run_n, nr, Ev, mn, dcut, surv, dE)
                else:
                    if fast:
                        energy_window(dg, ec, ny, base, dgr[i], pvx[i], pvy[i], b0, b1, b2, col_vx, col_h, col_k0,
                                      cvy, Eg, Ec, Ev)  # fmt: skip
                    else:
                        terms_slow(dg, ec, lo, nx, ny, ix, iy, rx[i], ry[i], goal[i, 0], goal[i, 1], D_clsn, dgr[i],
                                   pvx[i], pvy[i], b0, b1, b2, cix, ciy, cvx, cvy, Eg, Ec, Ev)  # fmt: skip
                    if has_rep or has_att:
                        for k in range(K):
                            if has_rep:
                                Ev[k] = Ev[k] + Erep[k] * brep
                            if has_att:
                                Ev[k] = Ev[k] + Eatt[k] * batt
                    mn = min_lanes(Ev)
                    if fixed_mode:
                        chosen[i] = first_min(Ev, K, mn)  # policy.argmin
                        stuck = stuck or chosen[i] < 0
                        continue
                    n = survivors(Ev, K, mn, dcut, surv, dE)
                nb = (n + 3) // 4
                weights(dE, inv_T, 4 * nb, wt, exp_bits, exp_scale)  # Eq. (7), unnormalised
                total, sg, ss, sc = sums(wt, surv, Eg, Ec, cvx, cvy, pvx[i], pvy[i], nb, block_sums)
                j = draw(wt, block_sums, nb, n, uniforms[e, t * R + i] * total)
                kc = surv[j]  # the chosen candidate
                chosen[i] = kc
                # the eligibility of robot i's own policy, Eq. (14)-(15), per robot and per weight row
                e0 = -(Eg[kc] - sg / total) / T
                e1 = -(e_smth(cvx, cvy, kc, pvx[i], pvy[i]) - ss / total) / T
                e2 = -(Ec[kc] - sc / total) / T
                el[i, 0] += e0
                el[i, 1] += e1
                el[i, 2] += e2
                if per_cell:
                    ce[q, 0] += e0
                    ce[q, 1] += e1
                    ce[q, 2] += e2
                if has_rep or has_att:
                    sr = 0.0
                    sa = 0.0
                    for jj in range(4 * nb):
                        sr += wt[jj] * Erep[surv[jj]]
                        sa += wt[jj] * Eatt[surv[jj]]
                    c = 3
                    if has_rep:
                        er = -(Erep[kc] - sr / total) / T
                        el[i, c] += er
                        if per_cell:
                            ce[q, c] += er
                        c += 1
                    if has_att:
                        ea = -(Eatt[kc] - sa / total) / T
                        el[i, c] += ea
                        if per_cell:
                            ce[q, c] += ea
            if stuck:
                failed += 1
                break
            for i in range(R):  # move: all at once
                if not active[i]:
                    continue
                k = chosen[i]
                lo, nx, ny = tb[i], tnx[i], tny[i]
                vx, vy = cvx[k], cvy[k]
                nrx, nry = rx[i] + vx, ry[i] + vy
                ixn, iyn = lx[i] + cix[k], ly[i] + ciy[k]
                # Dist is 1-Lipschitz, so the segment's clearance is at least min(Dist(r), Dist(r')) - |v|/2:
                # when that exceeds the path's clearance so far, the segment can neither collide nor lower d_min.
                bound = min(dist_at(dist, lo, nx, ny, lx[i], ly[i]), dist_at(dist, lo, nx, ny, ixn, iyn))
                bound -= 0.5 * math.sqrt(vx * vx + vy * vy) + 1e-9 * (1.0 + bound)
                if not (bound > clear[i] and bound > 0.0):
                    seg = segment_clearance(rx[i], ry[i], nrx, nry, W, H, rho[i], poly_x, poly_y, poly_off, circles)
                    clear[i] = min(clear[i], seg)
                    if seg <= 0.0:
                        r_coll[e, i, t] = True
                        coll[e, t] = True
                r_vel[e, i, t, 0] = vx
                r_vel[e, i, t, 1] = vy
                r_pos[e, i, t + 1, 0] = nrx
                r_pos[e, i, t + 1, 1] = nry
                rx[i], ry[i] = nrx, nry
                lx[i], ly[i] = ixn, iyn
                pvx[i], pvy[i] = vx, vy
                steps[i] += 1
                dgr[i], _ = lookup(dg, ec, lo, nx, ny, ixn, iyn, nrx, nry, goal[i, 0], goal[i, 1], D_clsn)
                arrived[i] = dgr[i] <= goal_radius[i]
            t += 1
            p = 0  # contacts: robot-robot, on the step just taken, for every pair with a mover
            for i in range(R):
                for j in range(i + 1, R):
                    if active[i] or active[j]:
                        dd = seg_distance(0.0, 0.0, px[i] - px[j], py[i] - py[j], rx[i] - rx[j], ry[i] - ry[j])
                        mind = min(mind, dd)
                        gp = dd - rho[i] - rho[j]
                        rclear[i] = min(rclear[i], max(gp, 0.0))
                        rclear[j] = min(rclear[j], max(gp, 0.0))
                        if gp <= 0.0:
                            pair_coll[e, p, t - 1] = True
                            coll[e, t - 1] = True
                            contact = True
                    p += 1
        # reward: every robot's, then the team's (mean, worst, or goal: robots' gaps scored by the contact only)
        for i in range(R):
            ci = clear[i] if how == GOAL else min(clear[i], rclear[i])
            Rs[i, 0], Rs[i, 1], Rs[i, 2] = reward(reward_params, steps[i], arrived[i], ci)
        if how == GOAL and contact:
            Rt = Rtt = Rtd = 0.0
        elif how == WORST:
            wi = 0
            for i in range(1, R):
                if Rs[i, 0] < Rs[wi, 0]:
                    wi = i
            Rt, Rtt, Rtd = Rs[wi, 0], Rs[wi, 1], Rs[wi, 2]
        else:
            Rt = Rtt = Rtd = 0.0
            for i in range(R):
                Rt += Rs[i, 0]
                Rtt += Rs[i, 1]
                Rtd += Rs[i, 2]
            Rt, Rtt, Rtd = Rt / R, Rtt / R, Rtd / R
        for k in range(nt):  # the robots' eligibilities summed in robot order
            tot[0, k] = el[0, k]
        for i in range(1, R):
            for k in range(nt):
                tot[0, k] += el[i, k]
        if not fixed_mode:  # update: each weight row's eligibility, per cell, per robot, or the team's sum
            update(learning, state.b, state.grad, counters, Rt, ce if per_cell else (el if selector.per_robot else tot))
        # record
        n_steps = 0
        all_arrived = True
        minc = np.inf
        for i in range(R):
            n_steps = max(n_steps, steps[i])
            all_arrived = all_arrived and arrived[i]
            out.robot_steps[e, i] = steps[i]
            out.robot_arrived[e, i] = arrived[i]
            out.robot_min_clearance[e, i] = min(clear[i], rclear[i])
            minc = min(minc, out.robot_min_clearance[e, i])
            out.robot_R[e, i], out.robot_R_time[e, i], out.robot_R_dist[e, i] = Rs[i, 0], Rs[i, 1], Rs[i, 2]
            for q in range(steps[i] + 1, S + 1):  # an arrived robot stays put
                r_pos[e, i, q, 0] = rx[i]
                r_pos[e, i, q, 1] = ry[i]
        if R > 1:  # the episode's path: robot 0's, standing still once arrived
            for q in range(n_steps + 1):
                pos[e, q, 0] = r_pos[e, 0, q, 0]
                pos[e, q, 1] = r_pos[e, 0, q, 1]
            for q in range(n_steps):
                vel[e, q, 0] = r_vel[e, 0, q, 0]
                vel[e, q, 1] = r_vel[e, 0, q, 1]
        out.steps[e] = n_steps
        out.arrived[e] = all_arrived
        out.min_clearance[e] = minc
        out.min_robot_distance[e] = mind
        out.R[e], out.R_time[e], out.R_dist[e] = Rt, Rtt, Rtd
        for k in range(nt):
            out.eligibility[e, k] = math.nan if fixed_mode else tot[0, k]
            out.b_after[e, k] = b[c0, k]  # state.b, updated in place, when learning
    return failed
