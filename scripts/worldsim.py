"""A lattice-tabulated numba simulator for the world search (scripts/search_world.py).

Not the project's compiled path (that is ``pathplan_cli.kernels``): a private,
self-contained copy of the rollout and of the paper's online rule (batch 1, no
baseline, no clipping), used to score many candidate worlds quickly. It reads
the same uniforms as ``learn.run`` (``rng.random((chunk, max_steps))`` per
chunk), and tabulates ``Dist`` and ``|goal - p|`` on the integer lattice
(MODEL.md, "Known properties"), so it needs ``step = 1`` and integer start,
goal, initial velocity and arena. ``check_against_reference`` compares it
with ``pathplan_cli.learn.reference_chunk`` episode by episode.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.objective import Scene


class Tables:
    """Everything the kernel needs, as arrays."""

    def __init__(self, world: World, experiment: Experiment):
        scene = Scene.build(world, experiment)
        self.scene = scene
        geo = scene.geometry
        for v in (*world.start, *world.goal, *world.initial_velocity, world.arena.width, world.arena.height):
            if float(v) != int(v):
                raise ValueError("worldsim needs integer start, goal, initial velocity and arena")
        if world.candidates.step != 1:
            raise ValueError("worldsim needs candidates.step = 1")
        pad = int(math.ceil(world.candidates.v_max)) + 1
        self.pad = pad
        W, H = int(world.arena.width), int(world.arena.height)
        xs = np.arange(-pad, W + pad + 1, dtype=float)
        ys = np.arange(-pad, H + pad + 1, dtype=float)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel()], axis=1)
        self.dist = geo.dist(pts).reshape(X.shape)
        g = scene.goal
        self.gdist = np.hypot(*(g[None, :] - pts).T).reshape(X.shape)
        self.cand = scene.candidates.astype(np.int64)
        self.candf = scene.candidates.copy()
        edges, owner = [], []
        for k, poly in enumerate(geo.polygons):
            n = len(poly)
            for i in range(n):
                edges.append((*poly[i], *poly[(i + 1) % n]))
                owner.append(k)
        self.edges = np.array(edges, dtype=float).reshape(-1, 4)
        self.owner = np.array(owner, dtype=np.int64)
        self.npoly = len(geo.polygons)
        self.circles = geo.circles.copy()
        self.W, self.H = float(W), float(H)
        self.rr = geo.robot_radius
        self.start = np.array(world.start, dtype=np.int64)
        self.v0 = np.array(world.initial_velocity, dtype=float)
        self.goal = scene.goal.copy()
        self.goal_radius = scene.goal_radius
        self.max_steps = scene.max_steps
        self.D = scene.D_clsn
        self.L = scene.L
        self.T = experiment.policy.temperature
        rw = experiment.reward
        self.rew = np.array(
            [
                rw.c1,
                rw.c2,
                rw.time.alpha,
                rw.time.beta,
                rw.time.gamma,
                rw.time.delta,
                rw.dist.alpha,
                rw.dist.beta,
                rw.dist.gamma,
                rw.dist.delta,
            ],
            dtype=float,
        )
        self.eps = experiment.learning.epsilon
        self.start_clear = float(geo.dist(scene.start[None])[0])

    def args(self):
        return (
            self.dist,
            self.gdist,
            self.pad,
            self.cand,
            self.candf,
            self.edges,
            self.owner,
            self.npoly,
            self.circles,
            self.W,
            self.H,
            self.rr,
            self.start,
            self.v0,
            self.goal,
            self.goal_radius,
            self.max_steps,
            self.D,
            self.L,
            self.T,
            self.rew,
            self.start_clear,
        )


# ------------------------------------------------------------------ geometry (as world.py)
@nb.njit(cache=True, inline="always")
def _cross(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@nb.njit(cache=True)
def _pseg(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    den = abx * abx + aby * aby
    t = 0.0
    if den > 0:
        t = (apx * abx + apy * aby) / den
    t = min(max(t, 0.0), 1.0)
    qx, qy = ax + t * abx, ay + t * aby
    return math.hypot(px - qx, py - qy)


@nb.njit(cache=True)
def _on(ox, oy, ax, ay, px, py, d):
    return d == 0 and min(ox, ax) <= px <= max(ox, ax) and min(oy, ay) <= py <= max(oy, ay)


@nb.njit(cache=True)
def _intersect(p1x, p1y, p2x, p2y, q1x, q1y, q2x, q2y):
    d1 = _cross(q1x, q1y, q2x, q2y, p1x, p1y)
    d2 = _cross(q1x, q1y, q2x, q2y, p2x, p2y)
    d3 = _cross(p1x, p1y, p2x, p2y, q1x, q1y)
    d4 = _cross(p1x, p1y, p2x, p2y, q2x, q2y)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return (
        _on(q1x, q1y, q2x, q2y, p1x, p1y, d1)
        or _on(q1x, q1y, q2x, q2y, p2x, p2y, d2)
        or _on(p1x, p1y, p2x, p2y, q1x, q1y, d3)
        or _on(p1x, p1y, p2x, p2y, q2x, q2y, d4)
    )


@nb.njit(cache=True)
def _inside(px, py, edges, owner, k):
    ins = False
    for e in range(edges.shape[0]):
        if owner[e] != k:
            continue
        x0, y0, x1, y1 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        if (y0 > py) != (y1 > py):
            xint = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
            if px < xint:
                ins = not ins
    return ins


@nb.njit(cache=True)
def seg_clear(ax, ay, bx, by, edges, owner, npoly, circles, W, H, rr):
    wa = max(min(min(ax, W - ax), min(ay, H - ay)), 0.0)
    wb = max(min(min(bx, W - bx), min(by, H - by)), 0.0)
    d = min(wa, wb)
    for k in range(npoly):
        hit = _inside(ax, ay, edges, owner, k) or _inside(bx, by, edges, owner, k)
        dk = np.inf
        for e in range(edges.shape[0]):
            if owner[e] != k:
                continue
            x0, y0, x1, y1 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
            if not hit and _intersect(ax, ay, bx, by, x0, y0, x1, y1):
                hit = True
            dk = min(dk, _pseg(ax, ay, x0, y0, x1, y1), _pseg(bx, by, x0, y0, x1, y1), _pseg(x0, y0, ax, ay, bx, by))
        if hit:
            dk = 0.0
        d = min(d, dk)
    for c in range(circles.shape[0]):
        d = min(d, max(_pseg(circles[c, 0], circles[c, 1], ax, ay, bx, by) - circles[c, 2], 0.0))
    return max(d - rr, 0.0)


@nb.njit(cache=True)
def _ach(x, a, b, g, d):
    if x < a:
        return 0.0
    if x < b:
        return 10.0 * (x - a) / (b - a)
    if x <= g:
        return 10.0
    if x < d:
        return 10.0 * (d - x) / (d - g)
    return 0.0


# ------------------------------------------------------------------ one episode
@nb.njit(cache=True)
def episode(
    b,
    u,
    det,
    dist,
    gdist,
    pad,
    cand,
    candf,
    edges,
    owner,
    npoly,
    circles,
    W,
    H,
    rr,
    start,
    v0,
    goal,
    goal_radius,
    max_steps,
    D,
    L,
    T,
    rew,
    start_clear,
    path,
    elig,
    colls,
):
    """Returns (steps, arrived, min_clearance, R, R_time, R_dist, first_collision); fills path, elig, colls."""
    K = cand.shape[0]
    e0 = np.empty(K)
    e1 = np.empty(K)
    e2 = np.empty(K)
    ev = np.empty(K)
    cw = np.empty(K)
    x, y = start[0], start[1]
    vpx, vpy = v0[0], v0[1]
    elig[:] = 0.0
    clear = start_clear
    path[0, 0], path[0, 1] = x, y
    arrived = gdist[x + pad, y + pad] <= goal_radius
    t = 0
    first = -1
    while (not arrived) and t < max_steps:
        g0 = gdist[x + pad, y + pad]
        m = np.inf
        im = 0
        for j in range(K):
            nx, ny = x + cand[j, 0] + pad, y + cand[j, 1] + pad
            g = gdist[nx, ny] - g0
            a = np.sign(g) * g * g
            dx, dy = candf[j, 0] - vpx, candf[j, 1] - vpy
            s = dx * dx + dy * dy
            dd = dist[nx, ny]
            c = D if dd <= 0.0 else -(min(dd, L) ** 2)
            e0[j], e1[j], e2[j] = a, s, c
            e = a * b[0] + s * b[1] + c * b[2]
            ev[j] = e
            if e < m:
                m = e
                im = j
        if det:
            i = im
        else:
            acc = 0.0
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            for j in range(K):
                w = math.exp(-(ev[j] - m) / T)
                acc += w
                cw[j] = acc
                s0 += w * e0[j]
                s1 += w * e1[j]
                s2 += w * e2[j]
            thr = u[t] * acc
            i = K - 1
            for j in range(K):
                if cw[j] > thr:
                    i = j
                    break
            elig[0] += -(e0[i] - s0 / acc) / T
            elig[1] += -(e1[i] - s1 / acc) / T
            elig[2] += -(e2[i] - s2 / acc) / T
        nx, ny = x + cand[i, 0], y + cand[i, 1]
        sc = seg_clear(float(x), float(y), float(nx), float(ny), edges, owner, npoly, circles, W, H, rr)
        clear = min(clear, sc)
        t += 1
        colls[t - 1] = sc <= 0.0
        if sc <= 0.0 and first < 0:
            first = t
        x, y = nx, ny
        vpx, vpy = candf[i, 0], candf[i, 1]
        path[t, 0], path[t, 1] = x, y
        if gdist[x + pad, y + pad] <= goal_radius:
            arrived = True
    rt = _ach(float(t), rew[2], rew[3], rew[4], rew[5]) if arrived else 0.0
    rd = _ach(clear, rew[6], rew[7], rew[8], rew[9])
    return t, arrived, clear, rew[0] * rt + rew[1] * rd, rt, rd, first


@nb.njit(cache=True)
def learn_chunk(
    b,
    eps,
    learn,
    U,
    dist,
    gdist,
    pad,
    cand,
    candf,
    edges,
    owner,
    npoly,
    circles,
    W,
    H,
    rr,
    start,
    v0,
    goal,
    goal_radius,
    max_steps,
    D,
    L,
    T,
    rew,
    start_clear,
    outR,
    outRt,
    outRd,
    outN,
    outArr,
    outCol,
    outB,
    outE,
):
    """Episodes over the rows of U; if learn, the paper's online update after each."""
    path = np.empty((max_steps + 1, 2), dtype=np.int64)
    elig = np.zeros(3)
    colls = np.zeros(max_steps, dtype=np.bool_)
    for k in range(U.shape[0]):
        n, arr, clr, R, rt, rd, first = episode(
            b,
            U[k],
            False,
            dist,
            gdist,
            pad,
            cand,
            candf,
            edges,
            owner,
            npoly,
            circles,
            W,
            H,
            rr,
            start,
            v0,
            goal,
            goal_radius,
            max_steps,
            D,
            L,
            T,
            rew,
            start_clear,
            path,
            elig,
            colls,
        )
        if learn:
            for q in range(3):
                b[q] += eps * R * elig[q]
        outR[k], outRt[k], outRd[k], outN[k], outArr[k], outCol[k] = R, rt, rd, n, arr, first
        outB[k, 0], outB[k, 1], outB[k, 2] = b[0], b[1], b[2]
        outE[k, 0], outE[k, 1], outE[k, 2] = elig[0], elig[1], elig[2]


# ------------------------------------------------------------------ Python front
def deterministic(tab: Tables, b) -> dict:
    path = np.zeros((tab.max_steps + 1, 2), dtype=np.int64)
    elig = np.zeros(3)
    colls = np.zeros(tab.max_steps, dtype=np.bool_)
    n, arr, clr, R, rt, rd, first = episode(
        np.asarray(b, float), np.zeros(tab.max_steps), True, *tab.args(), path, elig, colls
    )
    return {
        "steps": n,
        "arrived": bool(arr),
        "arrival": n if arr else None,
        "clearance": clr,
        "R": R,
        "R_time": rt,
        "R_dist": rd,
        "first_collision": first if first > 0 else None,
        "collisions": [int(t) + 1 for t in np.nonzero(colls[:n])[0]],
        "path": path[: n + 1].copy(),
    }


def run_chunks(tab: Tables, b0, seed: int, episodes: int, learn: bool = True, chunk: int = 1000, rng=None):
    """Episodes in chunks (rng.random((chunk, max_steps)) each, as learn.run). Returns dict of per-episode arrays."""
    rng = np.random.default_rng(seed) if rng is None else rng
    b = np.array(b0, dtype=float)
    out = {k: np.zeros(episodes) for k in ("R", "R_time", "R_dist")}
    out["N"] = np.zeros(episodes, np.int64)
    out["arrived"] = np.zeros(episodes, np.bool_)
    out["first_collision"] = np.zeros(episodes, np.int64)
    out["b"] = np.zeros((episodes, 3))
    out["elig"] = np.zeros((episodes, 3))
    done = 0
    while done < episodes:
        n = min(chunk, episodes - done)
        U = rng.random((n, tab.max_steps))
        s = slice(done, done + n)
        learn_chunk(
            b,
            tab.eps,
            learn,
            U,
            *tab.args(),
            out["R"][s],
            out["R_time"][s],
            out["R_dist"][s],
            out["N"][s],
            out["arrived"][s],
            out["first_collision"][s],
            out["b"][s],
            out["elig"][s],
        )
        done += n
    out["b_final"] = b
    return out


def check_against_reference(world: World, experiment: Experiment, episodes: int = 50, seed: int = 0) -> float:
    """Largest |R| and |b| difference against learn.reference_chunk over a short learning run."""
    from pathplan_cli import learn

    tab = Tables(world, experiment)
    exp = experiment.model_copy(update={"learning": experiment.learning.model_copy(update={"seed": seed})})
    st = learn.LearnerState.start(exp)
    got = []

    def sink(batch, state):
        got.append((batch.R[: batch.n].copy(), batch.b_after[: batch.n].copy()))

    learn.run(tab.scene, exp, st, episodes, chunk=1000, on_chunk=sink)
    R_ref = np.concatenate([g[0] for g in got])
    b_ref = np.concatenate([g[1] for g in got])
    mine = run_chunks(tab, exp.objective.weights, seed, episodes, learn=True)
    return float(max(np.abs(mine["R"] - R_ref).max(), np.abs(mine["b"] - b_ref).max()))
