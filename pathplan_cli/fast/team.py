"""The compiled team loop, mirroring :func:`pathplan_cli.learn.team.team_chunk` (``docs/model.md``, section 13).

Every robot gets the one-robot kernel's lattice tables for its own start, goal
and disc (:class:`pathplan_cli.fast.tables.ChunkRunner`), so one robot's step is the
pieces of :mod:`pathplan_cli.fast.step` exactly as :func:`pathplan_cli.fast.chunk.learn_chunk`
uses them; the interaction columns (repulsion, attraction against the others'
positions at ``t``) are added to ``E_v`` candidate by candidate, in the
reference's order. Then all robots move at once; robot-robot collisions are the
closest approach of two linearly moving centres (:func:`pathplan_cli.core.interaction.closest_approach`,
the same plane function compiled). Deviations from the reference are those of
the one-robot kernel (rounding of ``exp`` and of sums; the survivors' cut).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pathplan_cli import planar
from pathplan_cli.config import Experiment
from pathplan_cli.core.records import TeamBatch
from pathplan_cli.core.team import TeamScene
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast.chunk import reward
from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.step import (
    EXP_CUT,
    draw,
    energy_window,
    min_lanes,
    sums,
    survivor_terms,
    survivors,
    terms_slow,
    weights,
)
from pathplan_cli.fast.structs import Learning, RewardParams, Work
from pathplan_cli.fast.tables import ChunkRunner
from pathplan_cli.fast.team_step import dist_at_, interaction, lookup_at, team_update

seg_distance = njit(cache=True, nogil=True)(planar.point_segment_distance)


class Team(NamedTuple):
    """Per-robot tables and constants, robot ``i`` at row ``i``; tables flat, robot ``i``'s at
    ``tb[i]..tb[i+1]`` (each laid out as :class:`~pathplan_cli.fast.structs.Tables`)."""

    dg: np.ndarray
    ec: np.ndarray
    dist: np.ndarray
    tb: np.ndarray  # (R + 1,) int64
    nx: np.ndarray  # (R,) int64
    ny: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    off: np.ndarray  # (R, K) uint64: candidate offsets in robot i's table
    start: np.ndarray  # (R, 2)
    goal: np.ndarray  # (R, 2)
    v0: np.ndarray  # (R, 2)
    goal_radius: np.ndarray  # (R,)
    rho: np.ndarray  # (R,)
    dist_start: np.ndarray  # (R,)
    inter: np.ndarray  # (5,): has_rep, L_rr, D_rr, has_att, d_0
    worst: bool


@njit(cache=True, nogil=True)
def team_kernel(tm, cand, geo, rp, lp, b, grad, counters, uniforms, out, wk, Erep, Eatt, cr, ca):
    """Run ``len(uniforms)`` team episodes of :func:`pathplan_cli.learn.team.team_chunk`.

    ``b``, ``grad``: ``(1, 3 + m)`` shared weights, or ``(R, 3 + m)`` per-robot weights (robot ``i``
    plans with row ``i``, and row ``i`` learns from robot ``i``'s eligibility alone)."""
    (o_index, o_steps, o_pos, o_vel, o_coll, o_arr, o_minc, o_R, o_Rt, o_Rd, o_bb, o_ba, o_el,
     r_steps, r_pos, r_vel, r_coll, r_arr, r_minc, r_R, r_Rt, r_Rd, p_coll, o_mind) = out  # fmt: skip
    R = len(tm.nx)
    nt = b.shape[1]
    per_robot = b.shape[0] > 1
    has_rep, has_att = tm.inter[0] > 0, tm.inter[3] > 0
    K = cand.vx.shape[0]
    cvx, cvy, cix, ciy, nv = cand.vx, cand.vy, cand.ix, cand.iy, cand.nv
    col_vx, col_h, col_k0 = cand.col_vx, cand.col_h, cand.col_k0
    W, H, poly_x, poly_y, poly_off, circles, D_clsn, max_steps = geo
    Eg, Es, Ec, Ev, ks, cg, cs, cc, d, w, blk, wbits, wscale = wk
    T = lp.T
    dcut = EXP_CUT * T
    inv_T = 1.0 / T
    rx = np.zeros(R)
    ry = np.zeros(R)
    px = np.zeros(R)
    py = np.zeros(R)
    pvx = np.zeros(R)
    pvy = np.zeros(R)
    ixs = np.zeros(R, np.int64)
    iys = np.zeros(R, np.int64)
    dgr = np.zeros(R)
    clear = np.zeros(R)
    rclear = np.zeros(R)
    arrived = np.zeros(R, np.bool_)
    active = np.zeros(R, np.bool_)
    chosen = np.zeros(R, np.int64)
    steps = np.zeros(R, np.int64)
    el = np.zeros((R, nt))
    tot = np.zeros((1, nt))
    Rs = np.zeros((R, 3))
    for e in range(uniforms.shape[0]):
        o_index[e] = int(counters[0])
        for k in range(nt):
            o_bb[e, k] = b[0, k]  # per-robot: robot 0's row
        for q in range(max_steps):
            o_coll[e, q] = False
        for i in range(R):
            lo, ny = tm.tb[i], tm.ny[i]
            rx[i], ry[i] = tm.start[i, 0], tm.start[i, 1]
            pvx[i], pvy[i] = tm.v0[i, 0], tm.v0[i, 1]
            ixs[i], iys[i] = tm.sx[i], tm.sy[i]
            dgr[i], _ = lookup_at(tm.dg, tm.ec, lo, tm.nx[i], ny, ixs[i], iys[i], rx[i], ry[i],
                                  tm.goal[i, 0], tm.goal[i, 1], D_clsn)  # fmt: skip
            clear[i] = tm.dist_start[i]
            rclear[i] = np.inf
            arrived[i] = dgr[i] <= tm.goal_radius[i]
            steps[i] = 0
            for k in range(nt):
                el[i, k] = 0.0
            r_pos[e, i, 0, 0] = rx[i]
            r_pos[e, i, 0, 1] = ry[i]
            for q in range(max_steps):
                r_coll[e, i, q] = False
                r_vel[e, i, q, 0] = 0.0
                r_vel[e, i, q, 1] = 0.0
        for p in range(p_coll.shape[1]):
            for q in range(max_steps):
                p_coll[e, p, q] = False
        mind = np.inf
        for i in range(R):
            for j in range(i + 1, R):
                dd = math.hypot(rx[i] - rx[j], ry[i] - ry[j])
                mind = min(mind, dd)
                gp = max(dd - tm.rho[i] - tm.rho[j], 0.0)
                rclear[i] = min(rclear[i], gp)
                rclear[j] = min(rclear[j], gp)
        t = 0
        while t < max_steps:
            n_active = 0
            for i in range(R):
                active[i] = not arrived[i]
                n_active += active[i]
                px[i] = rx[i]
                py[i] = ry[i]
            if n_active == 0:
                break
            for i in range(R):
                if not active[i]:
                    continue
                ri = i if per_robot else 0  # robot i's weights
                b0, b1, b2 = b[ri, 0], b[ri, 1], b[ri, 2]
                b3 = b[ri, 3] if nt > 3 else 0.0
                b4 = b[ri, nt - 1] if nt > 4 else 0.0
                ba = b[ri, 3] if (has_att and not has_rep) else b4  # the attraction's weight: column 4, or 5
                lo, nx, ny = tm.tb[i], tm.nx[i], tm.ny[i]
                dg_tab, ec_tab, off = tm.dg, tm.ec, tm.off[i]  # robot i's table: at offset lo
                ix, iy = ixs[i], iys[i]
                fast = nv <= ix < nx - nv and nv <= iy < ny - nv
                base = lo + (ix - nv) * ny + iy
                if fast:
                    energy_window(dg_tab, ec_tab, ny, base, dgr[i], pvx[i], pvy[i], b0, b1, b2, col_vx, col_h,
                                  col_k0, cvy, Ev)  # fmt: skip
                else:
                    hi = tm.tb[i + 1]
                    terms_slow(dg_tab[lo:hi], ec_tab[lo:hi], nx, ny, ix, iy, rx[i], ry[i], tm.goal[i, 0],
                               tm.goal[i, 1], D_clsn, dgr[i], pvx[i], pvy[i], b0, b1, b2, cix, ciy, cvx, cvy,
                               Eg, Es, Ec, Ev)  # fmt: skip
                if has_rep or has_att:
                    interaction(i, rx[i], ry[i], px, py, tm.rho, tm.inter, cvx, cvy, Erep, Eatt)
                    for k in range(K):  # in the order of objective.energy: column 4, then 5
                        if has_rep:
                            Ev[k] = Ev[k] + Erep[k] * b3
                        if has_att:
                            Ev[k] = Ev[k] + Eatt[k] * ba
                m = min_lanes(Ev)
                n = survivors(Ev, K, m, dcut, ks, d)
                survivor_terms(ks, n, fast, dg_tab, ec_tab, base, off, dgr[i], pvx[i], pvy[i], cvx, cvy, Eg, Es,
                               Ec, cg, cs, cc, d)  # fmt: skip
                nb = (n + 3) // 4
                if has_rep or has_att:
                    for j in range(4 * nb):
                        cr[j] = Erep[ks[j]] if j < n and has_rep else 0.0
                        ca[j] = Eatt[ks[j]] if j < n and has_att else 0.0
                weights(d, inv_T, 4 * nb, w, wbits, wscale)  # Eq. (7), unnormalised
                total, sg, ss, sc = sums(w, cg, cs, cc, nb, blk)
                sr = 0.0
                sa = 0.0
                if has_rep or has_att:
                    for j in range(4 * nb):
                        sr += w[j] * cr[j]
                        sa += w[j] * ca[j]
                j = draw(w, blk, nb, n, uniforms[e, t * R + i] * total)
                chosen[i] = ks[j]
                # eligibility of robot i's own policy, Eq. (14)-(15)
                el[i, 0] += -(cg[j] - sg / total) / T
                el[i, 1] += -(cs[j] - ss / total) / T
                el[i, 2] += -(cc[j] - sc / total) / T
                c = 3
                if has_rep:
                    el[i, c] += -(cr[j] - sr / total) / T
                    c += 1
                if has_att:
                    el[i, c] += -(ca[j] - sa / total) / T
            for i in range(R):  # all move at once
                if not active[i]:
                    continue
                k = chosen[i]
                nx, ny, lo = tm.nx[i], tm.ny[i], tm.tb[i]
                vx, vy = cvx[k], cvy[k]
                nrx, nry = rx[i] + vx, ry[i] + vy
                ixn, iyn = ixs[i] + cix[k], iys[i] + ciy[k]
                bound = min(dist_at_(tm.dist, lo, nx, ny, ixs[i], iys[i]), dist_at_(tm.dist, lo, nx, ny, ixn, iyn))
                bound -= 0.5 * math.sqrt(vx * vx + vy * vy) + 1e-9 * (1.0 + bound)
                if not (bound > clear[i] and bound > 0.0):
                    seg = segment_clearance(rx[i], ry[i], nrx, nry, W, H, tm.rho[i], poly_x, poly_y, poly_off, circles)
                    clear[i] = min(clear[i], seg)
                    if seg <= 0.0:
                        r_coll[e, i, t] = True
                        o_coll[e, t] = True
                r_vel[e, i, t, 0] = vx
                r_vel[e, i, t, 1] = vy
                r_pos[e, i, t + 1, 0] = nrx
                r_pos[e, i, t + 1, 1] = nry
                rx[i], ry[i] = nrx, nry
                ixs[i], iys[i] = ixn, iyn
                pvx[i], pvy[i] = vx, vy
                steps[i] += 1
                dgr[i], _ = lookup_at(tm.dg, tm.ec, lo, nx, ny, ixn, iyn, nrx, nry, tm.goal[i, 0], tm.goal[i, 1],
                                      D_clsn)  # fmt: skip
                arrived[i] = dgr[i] <= tm.goal_radius[i]
            t += 1
            p = 0
            for i in range(R):
                for j in range(i + 1, R):
                    if active[i] or active[j]:
                        dd = seg_distance(0.0, 0.0, px[i] - px[j], py[i] - py[j], rx[i] - rx[j], ry[i] - ry[j])
                        mind = min(mind, dd)
                        gp = dd - tm.rho[i] - tm.rho[j]
                        rclear[i] = min(rclear[i], max(gp, 0.0))
                        rclear[j] = min(rclear[j], max(gp, 0.0))
                        if gp <= 0.0:
                            p_coll[e, p, t - 1] = True
                            o_coll[e, t - 1] = True
                    p += 1
        # reward per robot, then the team's (mean or worst)
        for i in range(R):
            Rs[i, 0], Rs[i, 1], Rs[i, 2] = reward(rp, steps[i], arrived[i], min(clear[i], rclear[i]))
        if tm.worst:
            best = 0
            for i in range(1, R):
                if Rs[i, 0] < Rs[best, 0]:
                    best = i
            Rt, Rtt, Rtd = Rs[best, 0], Rs[best, 1], Rs[best, 2]
        else:
            Rt = Rtt = Rtd = 0.0
            for i in range(R):
                Rt += Rs[i, 0]
                Rtt += Rs[i, 1]
                Rtd += Rs[i, 2]
            Rt, Rtt, Rtd = Rt / R, Rtt / R, Rtd / R
        for k in range(nt):
            tot[0, k] = el[0, k]
        for i in range(1, R):
            for k in range(nt):
                tot[0, k] += el[i, k]
        team_update(lp, b, grad, counters, Rt, el if per_robot else tot)
        # record
        n_steps = 0
        all_arrived = True
        minc = np.inf
        for i in range(R):
            n_steps = max(n_steps, steps[i])
            all_arrived = all_arrived and arrived[i]
            r_steps[e, i] = steps[i]
            r_arr[e, i] = arrived[i]
            r_minc[e, i] = min(clear[i], rclear[i])
            minc = min(minc, r_minc[e, i])
            r_R[e, i], r_Rt[e, i], r_Rd[e, i] = Rs[i, 0], Rs[i, 1], Rs[i, 2]
            for q in range(steps[i] + 1, max_steps + 1):
                r_pos[e, i, q, 0] = rx[i]
                r_pos[e, i, q, 1] = ry[i]
        for q in range(n_steps + 1):  # robot 0's, standing still once arrived
            o_pos[e, q, 0] = r_pos[e, 0, q, 0]
            o_pos[e, q, 1] = r_pos[e, 0, q, 1]
        for q in range(n_steps):
            o_vel[e, q, 0] = r_vel[e, 0, q, 0]
            o_vel[e, q, 1] = r_vel[e, 0, q, 1]
        o_steps[e] = n_steps
        o_arr[e] = all_arrived
        o_minc[e] = minc
        o_mind[e] = mind
        o_R[e], o_Rt[e], o_Rd[e] = Rt, Rtt, Rtd
        for k in range(nt):
            o_el[e, k] = tot[0, k]
            o_ba[e, k] = b[0, k]


OUT_FIELDS = (
    "index steps positions velocities collided arrived min_clearance R R_time R_dist b_before b_after eligibility "
    "robot_steps robot_positions robot_velocities robot_collided robot_arrived robot_min_clearance robot_R "
    "robot_R_time robot_R_dist pair_collided min_robot_distance"
).split()


class TeamRunner:
    """The compiled chunk runner for one :class:`~pathplan_cli.core.team.TeamScene`, called like
    :func:`pathplan_cli.learn.team.team_chunk`. Raises PathplanError where a robot's lattice cannot be
    tabulated exactly (as :func:`pathplan_cli.fast.make_runner`)."""

    def __init__(self, team: TeamScene) -> None:
        self.team = team
        runners = [ChunkRunner(s) for s in team.robots]
        self.candidates = runners[0].candidates
        sizes = [r.table_cells for r in runners]
        tb = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        ny = np.array([r.tables.ny for r in runners], np.int64)
        offs = np.stack([((r.candidates.ix + r.nv) * r.tables.ny + r.candidates.iy).astype(np.uint64) for r in runners])
        w0 = runners[0].world
        self.geo = (w0.W, w0.H, w0.poly_x, w0.poly_y, w0.poly_off, w0.circles, w0.D_clsn, w0.max_steps)
        has_rep, has_att = team.rep is not None, team.att is not None
        L_rr, D_rr = team.rep if has_rep else (1.0, 0.0)
        self.tm = Team(
            dg=np.concatenate([r.tables.dg for r in runners]),
            ec=np.concatenate([r.tables.ec for r in runners]),
            dist=np.concatenate([r.tables.dist for r in runners]),
            tb=tb,
            nx=np.array([r.tables.nx for r in runners], np.int64),
            ny=ny,
            sx=np.array([r.tables.sx for r in runners], np.int64),
            sy=np.array([r.tables.sy for r in runners], np.int64),
            off=np.ascontiguousarray(offs),
            start=np.array([s.start for s in team.robots], float),
            goal=np.array([s.goal for s in team.robots], float),
            v0=np.array([s.v0 for s in team.robots], float),
            goal_radius=np.array([s.goal_radius for s in team.robots], float),
            rho=np.array(team.radii, float),
            dist_start=np.array([r.world.dist_start for r in runners], float),
            inter=np.array([float(has_rep), L_rr, D_rr, float(has_att), team.att if has_att else 0.0]),
            worst=team.combine == "worst",
        )

    def __call__(self, team: TeamScene, experiment: Experiment, state, uniforms: np.ndarray, out: TeamBatch) -> None:
        if team is not self.team:
            raise PathplanError("fast path: this runner was tabulated for another team; make a new one")
        uniforms = np.ascontiguousarray(uniforms, dtype=float)
        n = uniforms.shape[0]
        if uniforms.ndim != 2 or uniforms.shape[1] != team.draws or n > out.capacity:
            raise PathplanError(
                f"fast path: uniforms must be (n <= {out.capacity}, {team.draws}), got {uniforms.shape}"
            )
        lp, rw = experiment.learning, experiment.reward
        rp = RewardParams(
            float(rw.c1), float(rw.c2),
            float(rw.time.alpha), float(rw.time.beta), float(rw.time.gamma), float(rw.time.delta),
            float(rw.dist.alpha), float(rw.dist.beta), float(rw.dist.gamma), float(rw.dist.delta),
        )  # fmt: skip
        learning = Learning(
            float(experiment.policy.temperature), float(lp.epsilon), int(lp.batch), int(lp.baseline),
            bool(lp.clip_weights),
        )  # fmt: skip
        shape = np.shape(state.b)
        if shape != (team.n_terms,) and shape != (team.size, team.n_terms):
            raise PathplanError(
                f"fast path: weights of shape {shape}, the team has {team.n_terms} terms and {team.size} robots"
            )
        b = np.array(state.b, dtype=float).reshape(-1, team.n_terms)  # (1, K) shared or (R, K) per robot
        grad = np.array(state.grad, dtype=float).reshape(-1, team.n_terms)
        counters = np.array([state.episode, state.baseline], dtype=float)
        K = len(self.candidates.vx)
        work = Work.empty(K)
        kp = len(work.Eg)
        extra = (np.zeros(kp), np.zeros(kp), np.zeros(kp), np.zeros(kp))
        outputs = tuple(getattr(out, name) for name in OUT_FIELDS)
        team_kernel(self.tm, self.candidates, self.geo, rp, learning, b, grad, counters, uniforms, outputs, work,
                    *extra)  # fmt: skip
        out.n = n
        state.b[:] = b.reshape(shape)
        state.grad[:] = grad.reshape(shape)
        state.episode = int(counters[0])
        state.baseline = float(counters[1])
