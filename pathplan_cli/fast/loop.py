"""The compiled loop over episodes of R >= 1 robots, mirroring :func:`pathplan_cli.learn.reinforce.reference_chunk`.

One kernel, :func:`episodes`, runs the reference's phases for every episode - rollout
-> reward -> eligibility -> update -> record - over one parameter structure
(:class:`~pathplan_cli.fast.structs.Model`):

* the rollout is :func:`pathplan_cli.core.team.team_rollout`: at step ``t`` every robot
  that has not arrived chooses against the others' positions at ``t``
  (:func:`choose`, by the pieces of :mod:`pathplan_cli.fast.step`, Eq. 1-7 and the
  interaction columns), then all move at once (:func:`move`) and robot-robot contacts are
  the closest approach of two linearly moving centres (:func:`contacts`); it sums each
  robot's eligibility ``sum_t e_k(t)`` (Eq. 14-15) on the way;
* :func:`finish` scores the robots (:func:`pathplan_cli.fast.learning.reward`, Sect. 4.1),
  combines them (mean or worst), updates the weights
  (:func:`pathplan_cli.fast.learning.update`, Eq. 16) and fills the record.

The deterministic argmin (the paper's Figs. 5-6) is a mode of the same loop: given
``fixed`` weights, one episode per row, every robot takes the first minimiser of
``E_v`` (``policy.argmin``), nothing learns and the eligibility is NaN.

Deviations from the reference: those of :mod:`pathplan_cli.fast.step` and
:mod:`pathplan_cli.fast.geometry` (rounding), ``<E_k> = (sum_v w E_k) / sum_v w``
instead of ``(w / sum w) @ E``, and the segment check is skipped when the Lipschitz
bound ``min(Dist(r), Dist(r')) - |v|/2`` proves the step can neither collide nor lower
``d_min`` (that skip changes no result). Weights and eligibilities agree with the
reference to ~1e-12 relative in the tests, and a sampled action can differ only when
``u * total`` falls within rounding of a cumulative-weight boundary; trajectories,
collisions and arrivals agree exactly in the tests (``tests/test_kernels.py``,
``tests/test_team_kernel.py``).

The helpers are inlined into the loop (``inline="always"``): called per robot step with
the structures' arrays they would cost an atomic incref and decref per array.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pathplan_cli import planar
from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.learning import reward, update, weight_row
from pathplan_cli.fast.step import (
    EXP_CUT,
    dist_at,
    draw,
    energy_window,
    first_min,
    interaction,
    lookup,
    min_lanes,
    sums,
    survivor_terms,
    survivors,
    terms_slow,
    weights,
)

seg_distance = njit(cache=True, nogil=True)(planar.point_segment_distance)
INLINE = dict(cache=True, nogil=True, inline="always")


@njit(**INLINE)
def begin(m, b, counters, e, fixed_mode, out, ws):
    """Episode ``e``'s record header and every robot at its start; returns the closest two centres."""
    rb, sel = m.robots, m.sel
    R, nt, S = len(rb.nx), b.shape[1], m.arena.max_steps
    out.index[e] = e if fixed_mode else int(counters[0])
    c0 = weight_row(sel, 0, rb.start[0, 0], rb.start[0, 1])  # the record's weights: robot 0's at its start
    for k in range(nt):
        out.b_before[e, k] = b[c0, k]
    for q in range(S):
        out.collided[e, q] = False
    for i in range(R):
        ws.rx[i], ws.ry[i] = rb.start[i, 0], rb.start[i, 1]
        ws.pvx[i], ws.pvy[i] = rb.v0[i, 0], rb.v0[i, 1]
        ws.ix[i], ws.iy[i] = rb.sx[i], rb.sy[i]
        ws.dgr[i], _ = lookup(rb.dg, rb.ec, rb.tb[i], rb.nx[i], rb.ny[i], ws.ix[i], ws.iy[i], ws.rx[i], ws.ry[i],
                              rb.goal[i, 0], rb.goal[i, 1], m.arena.D_clsn)  # fmt: skip
        ws.clear[i] = rb.dist_start[i]
        ws.rclear[i] = np.inf
        ws.arrived[i] = ws.dgr[i] <= rb.goal_radius[i]
        ws.steps[i] = 0
        for k in range(nt):
            ws.el[i, k] = 0.0
        out.robot_positions[e, i, 0, 0] = ws.rx[i]
        out.robot_positions[e, i, 0, 1] = ws.ry[i]
        if R > 1:  # a robot alone: these are the episode's, written as it moves
            for q in range(S):
                out.robot_collided[e, i, q] = False
                out.robot_velocities[e, i, q, 0] = 0.0
                out.robot_velocities[e, i, q, 1] = 0.0
    for r in range(ws.ce.shape[0]):
        for k in range(nt):
            ws.ce[r, k] = 0.0
    for p in range(out.pair_collided.shape[1]):
        for q in range(S):
            out.pair_collided[e, p, q] = False
    mind = np.inf
    for i in range(R):
        for j in range(i + 1, R):
            dd = math.hypot(ws.rx[i] - ws.rx[j], ws.ry[i] - ws.ry[j])
            mind = min(mind, dd)
            gp = max(dd - rb.rho[i] - rb.rho[j], 0.0)
            ws.rclear[i] = min(ws.rclear[i], gp)
            ws.rclear[j] = min(ws.rclear[j], gp)
    return mind


@njit(**INLINE)
def choose(m, b, i, u, fixed_mode, wk, ws):
    """Robot ``i``'s candidate at this step: ``E_v`` of all K (Eq. 1-5 and the interaction columns,
    in the order of ``objective.energy``), then the argmin (``fixed_mode``) or the Boltzmann draw
    with uniform ``u`` among the survivors (Eq. 7), adding its eligibility (Eq. 14-15) to ``ws.el[i]``
    and to its weight row's ``ws.ce``. Returns the candidate, or -1 where ``E_v`` is not finite."""
    rb, cand, inter = m.robots, m.cand, m.arena.inter
    K, nv, nt = cand.vx.shape[0], cand.nv, b.shape[1]
    has_rep, has_att = inter[0] > 0, inter[3] > 0
    T = m.lp.T
    q = weight_row(m.sel, i, ws.rx[i], ws.ry[i])  # b(r_t) of robot i (Sect. 4.3, section 13)
    b0, b1, b2 = b[q, 0], b[q, 1], b[q, 2]
    lo, nx, ny = rb.tb[i], rb.nx[i], rb.ny[i]
    ix, iy = ws.ix[i], ws.iy[i]
    fast = nv <= ix < nx - nv and nv <= iy < ny - nv
    base = lo + (ix - nv) * ny + iy
    if fast:
        energy_window(rb.dg, rb.ec, ny, base, ws.dgr[i], ws.pvx[i], ws.pvy[i], b0, b1, b2, cand.col_vx, cand.col_h,
                      cand.col_k0, cand.vy, wk.Ev)  # fmt: skip
    else:
        terms_slow(rb.dg, rb.ec, lo, nx, ny, ix, iy, ws.rx[i], ws.ry[i], rb.goal[i, 0], rb.goal[i, 1], m.arena.D_clsn,
                   ws.dgr[i], ws.pvx[i], ws.pvy[i], b0, b1, b2, cand.ix, cand.iy, cand.vx, cand.vy, wk.Eg, wk.Es,
                   wk.Ec, wk.Ev)  # fmt: skip
    if has_rep or has_att:
        brep = b[q, 3] if has_rep else 0.0
        batt = b[q, nt - 1] if has_att else 0.0
        interaction(i, ws.rx[i], ws.ry[i], ws.px, ws.py, rb.rho, inter, cand.vx, cand.vy, wk.Erep, wk.Eatt)
        for k in range(K):
            if has_rep:
                wk.Ev[k] = wk.Ev[k] + wk.Erep[k] * brep
            if has_att:
                wk.Ev[k] = wk.Ev[k] + wk.Eatt[k] * batt
    mn = min_lanes(wk.Ev)
    if fixed_mode:
        return first_min(wk.Ev, K, mn)
    n = survivors(wk.Ev, K, mn, EXP_CUT * T, wk.ks, wk.d)
    survivor_terms(wk.ks, n, fast, rb.dg, rb.ec, base, rb.off[i], ws.dgr[i], ws.pvx[i], ws.pvy[i], cand.vx, cand.vy,
                   wk.Eg, wk.Es, wk.Ec, wk.cg, wk.cs, wk.cc, wk.d)  # fmt: skip
    nb = (n + 3) // 4
    if has_rep or has_att:
        for j in range(4 * nb):
            wk.cr[j] = wk.Erep[wk.ks[j]] if j < n and has_rep else 0.0
            wk.ca[j] = wk.Eatt[wk.ks[j]] if j < n and has_att else 0.0
    weights(wk.d, 1.0 / T, 4 * nb, wk.w, wk.wbits, wk.wscale)  # Eq. (7), unnormalised
    total, sg, ss, sc = sums(wk.w, wk.cg, wk.cs, wk.cc, nb, wk.blk)
    sr = 0.0
    sa = 0.0
    if has_rep or has_att:
        for j in range(4 * nb):
            sr += wk.w[j] * wk.cr[j]
            sa += wk.w[j] * wk.ca[j]
    j = draw(wk.w, wk.blk, nb, n, u * total)
    e0 = -(wk.cg[j] - sg / total) / T  # Eq. (14)-(15)
    e1 = -(wk.cs[j] - ss / total) / T
    e2 = -(wk.cc[j] - sc / total) / T
    ws.el[i, 0] += e0
    ws.el[i, 1] += e1
    ws.el[i, 2] += e2
    if ws.ce.shape[0] > 1:
        ws.ce[q, 0] += e0
        ws.ce[q, 1] += e1
        ws.ce[q, 2] += e2
    c = 3
    if has_rep:
        er = -(wk.cr[j] - sr / total) / T
        ws.el[i, c] += er
        if ws.ce.shape[0] > 1:
            ws.ce[q, c] += er
        c += 1
    if has_att:
        ea = -(wk.ca[j] - sa / total) / T
        ws.el[i, c] += ea
        if ws.ce.shape[0] > 1:
            ws.ce[q, c] += ea
    return np.int64(wk.ks[j])


@njit(**INLINE)
def move(m, i, t, e, out, ws):
    """Robot ``i`` takes its chosen candidate: ``r_{t+1} = r_t + v``, the segment's clearance (skipped
    where the Lipschitz bound proves it can neither collide nor lower ``d_min``), the record, arrival."""
    rb, cand, ar = m.robots, m.cand, m.arena
    k = ws.chosen[i]
    lo, nx, ny = rb.tb[i], rb.nx[i], rb.ny[i]
    vx, vy = cand.vx[k], cand.vy[k]
    rx, ry = ws.rx[i], ws.ry[i]
    nrx, nry = rx + vx, ry + vy
    ixn, iyn = ws.ix[i] + cand.ix[k], ws.iy[i] + cand.iy[k]
    # Dist is 1-Lipschitz, so the segment's clearance is at least min(Dist(r), Dist(r')) - |v|/2:
    # when that already exceeds the path's clearance so far, the segment can neither collide nor lower d_min.
    bound = min(dist_at(rb.dist, lo, nx, ny, ws.ix[i], ws.iy[i]), dist_at(rb.dist, lo, nx, ny, ixn, iyn))
    bound -= 0.5 * math.sqrt(vx * vx + vy * vy) + 1e-9 * (1.0 + bound)
    if not (bound > ws.clear[i] and bound > 0.0):
        seg = segment_clearance(rx, ry, nrx, nry, ar.W, ar.H, rb.rho[i], ar.poly_x, ar.poly_y, ar.poly_off,
                                ar.circles)  # fmt: skip
        ws.clear[i] = min(ws.clear[i], seg)
        if seg <= 0.0:
            out.robot_collided[e, i, t] = True
            out.collided[e, t] = True
    out.robot_velocities[e, i, t, 0] = vx
    out.robot_velocities[e, i, t, 1] = vy
    out.robot_positions[e, i, t + 1, 0] = nrx
    out.robot_positions[e, i, t + 1, 1] = nry
    ws.rx[i], ws.ry[i] = nrx, nry
    ws.ix[i], ws.iy[i] = ixn, iyn
    ws.pvx[i], ws.pvy[i] = vx, vy
    ws.steps[i] += 1
    ws.dgr[i], _ = lookup(rb.dg, rb.ec, lo, nx, ny, ixn, iyn, nrx, nry, rb.goal[i, 0], rb.goal[i, 1], ar.D_clsn)
    ws.arrived[i] = ws.dgr[i] <= rb.goal_radius[i]


@njit(**INLINE)
def contacts(m, t, e, mind, out, ws):
    """Robot-robot contacts on the step just taken (``t - 1 -> t``) for every pair with a mover; returns
    the closest two centres came so far."""
    rho, R = m.robots.rho, len(m.robots.nx)
    p = 0
    for i in range(R):
        for j in range(i + 1, R):
            if ws.active[i] or ws.active[j]:
                dd = seg_distance(0.0, 0.0, ws.px[i] - ws.px[j], ws.py[i] - ws.py[j], ws.rx[i] - ws.rx[j],
                                  ws.ry[i] - ws.ry[j])  # fmt: skip
                mind = min(mind, dd)
                gp = dd - rho[i] - rho[j]
                ws.rclear[i] = min(ws.rclear[i], max(gp, 0.0))
                ws.rclear[j] = min(ws.rclear[j], max(gp, 0.0))
                if gp <= 0.0:
                    out.pair_collided[e, p, t - 1] = True
                    out.collided[e, t - 1] = True
            p += 1
    return mind


@njit(**INLINE)
def finish(m, st, b, e, fixed_mode, mind, out, ws):
    """Every robot's reward and the team's (mean or worst), the update (Eq. 16), the record."""
    rb, S = m.robots, m.arena.max_steps
    R, nt = len(rb.nx), b.shape[1]
    for i in range(R):
        ws.Rs[i, 0], ws.Rs[i, 1], ws.Rs[i, 2] = reward(m.rp, ws.steps[i], ws.arrived[i], min(ws.clear[i], ws.rclear[i]))
    if m.arena.worst:
        w = 0
        for i in range(1, R):
            if ws.Rs[i, 0] < ws.Rs[w, 0]:
                w = i
        Rt, Rtt, Rtd = ws.Rs[w, 0], ws.Rs[w, 1], ws.Rs[w, 2]
    else:
        Rt = Rtt = Rtd = 0.0
        for i in range(R):
            Rt += ws.Rs[i, 0]
            Rtt += ws.Rs[i, 1]
            Rtd += ws.Rs[i, 2]
        Rt, Rtt, Rtd = Rt / R, Rtt / R, Rtd / R
    for k in range(nt):  # the robots' eligibilities summed in robot order
        ws.tot[0, k] = ws.el[0, k]
    for i in range(1, R):
        for k in range(nt):
            ws.tot[0, k] += ws.el[i, k]
    if not fixed_mode:  # each weight row's eligibility: per cell, per robot, or the team's sum
        update(
            m.lp,
            st.b,
            st.grad,
            st.counters,
            Rt,
            ws.ce if ws.ce.shape[0] > 1 else (ws.el if m.sel.per_robot else ws.tot),
        )
    n_steps = 0
    all_arrived = True
    minc = np.inf
    for i in range(R):
        n_steps = max(n_steps, ws.steps[i])
        all_arrived = all_arrived and ws.arrived[i]
        out.robot_steps[e, i] = ws.steps[i]
        out.robot_arrived[e, i] = ws.arrived[i]
        out.robot_min_clearance[e, i] = min(ws.clear[i], ws.rclear[i])
        minc = min(minc, out.robot_min_clearance[e, i])
        out.robot_R[e, i], out.robot_R_time[e, i], out.robot_R_dist[e, i] = ws.Rs[i, 0], ws.Rs[i, 1], ws.Rs[i, 2]
        for q in range(ws.steps[i] + 1, S + 1):  # an arrived robot stays put
            out.robot_positions[e, i, q, 0] = ws.rx[i]
            out.robot_positions[e, i, q, 1] = ws.ry[i]
    if R > 1:  # the episode's path: robot 0's, standing still once arrived
        for q in range(n_steps + 1):
            out.positions[e, q, 0] = out.robot_positions[e, 0, q, 0]
            out.positions[e, q, 1] = out.robot_positions[e, 0, q, 1]
        for q in range(n_steps):
            out.velocities[e, q, 0] = out.robot_velocities[e, 0, q, 0]
            out.velocities[e, q, 1] = out.robot_velocities[e, 0, q, 1]
    out.steps[e] = n_steps
    out.arrived[e] = all_arrived
    out.min_clearance[e] = minc
    out.min_robot_distance[e] = mind
    out.R[e], out.R_time[e], out.R_dist[e] = Rt, Rtt, Rtd
    c0 = weight_row(m.sel, 0, rb.start[0, 0], rb.start[0, 1])
    bb = b if fixed_mode else st.b
    for k in range(nt):
        out.eligibility[e, k] = math.nan if fixed_mode else ws.tot[0, k]
        out.b_after[e, k] = bb[c0, k]


@njit(cache=True, nogil=True)
def episodes(m, st, uniforms, fixed, out, wk, ws):
    """Run the chunk's episodes into ``out`` (rows ``0..n-1``); returns how many stopped because
    ``E_v`` was not finite (argmin mode only: the caller refuses such weights).

    Learning (``fixed`` empty): ``len(uniforms)`` episodes at the learner's weights ``st.b``
    (mutated, with ``st.grad`` and ``st.counters``), robot ``i`` at step ``t`` drawing with
    ``uniforms[e, t * R + i]``. Argmin mode: one deterministic episode per row of ``fixed``
    (n, rows, terms), nothing learned."""
    R, S = len(m.robots.nx), m.arena.max_steps
    fixed_mode = fixed.shape[0] > 0
    failed = 0
    for e in range(fixed.shape[0] if fixed_mode else uniforms.shape[0]):
        b = fixed[e] if fixed_mode else st.b
        mind = begin(m, b, st.counters, e, fixed_mode, out, ws)
        t = 0
        stuck = False
        while t < S and not stuck:
            n_active = 0
            for i in range(R):
                ws.active[i] = not ws.arrived[i]
                n_active += ws.active[i]
                ws.px[i] = ws.rx[i]
                ws.py[i] = ws.ry[i]
            if n_active == 0:
                break
            for i in range(R):
                if ws.active[i]:
                    ws.chosen[i] = choose(m, b, i, 0.0 if fixed_mode else uniforms[e, t * R + i], fixed_mode, wk, ws)
                    stuck = stuck or ws.chosen[i] < 0
            if stuck:
                failed += 1
                break
            for i in range(R):  # all move at once
                if ws.active[i]:
                    move(m, i, t, e, out, ws)
            t += 1
            if R > 1:
                mind = contacts(m, t, e, mind, out, ws)
        finish(m, st, b, e, fixed_mode, mind, out, ws)
    return failed
