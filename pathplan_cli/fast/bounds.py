"""Skipping candidates that provably cannot survive the cut (``E_v - min E_v > EXP_CUT * T``).

The K candidates are cut into *blocks*: up to :data:`BLOCK` consecutive candidates of one column
of the window (one ``vx``, ``vy`` from ``ya`` to ``yb``). Per robot step, :func:`block_bounds`
gives each block a lower bound of its ``E_v`` from the terms' ranges over the block:

* ``E_goal = sgn(G) G^2``, ``G = |r + v - goal| - |r - goal|``, is increasing in ``|r + v - goal|``,
  whose least and largest value over the block's segment of ``v`` take one square root each;
* ``E_smth = |v - v_prev|^2``: its least and largest value over the segment;
* ``E_clsn`` and the interaction columns: their ranges over the whole table (``[-L^2, D_clsn]``,
  ``[-L_rr^2, D_rr]``, ``E_att >= 0``);

each term's weight picks the end (so negative and zero weights hold). The threshold is an upper
bound of ``min E_v`` (:func:`energy_at` ``v_prev``, or :func:`least_block`) + ``EXP_CUT * T`` + a
margin for rounding (1e-9 of the terms' magnitudes, against rounding of ~1e-16);
:func:`evaluate_runs` computes ``E_v`` of each column from its first to its last block whose bound
is not above it. A block skipped so has every ``E_v`` above ``min E_v + EXP_CUT * T``: no survivor,
and not the minimum. So the minimum (:func:`min_runs`), the survivors in ascending ``k``
(:func:`survivors_runs`), their ``E_v`` and all that follows are those of the full evaluation, bit
for bit (``E_v`` of an evaluated candidate is formed by the arithmetic of
:func:`~pathplan_cli.fast.step.energy_window`). A NaN bound, or a threshold that is not finite,
evaluates. The loop (``fast.loop``) takes the full pass instead when more than 3/4 of the blocks
pass (:func:`passing`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BLOCK = 8
"""Candidates per block (at most; a column's last block holds the rest)."""

MARGIN = 1e-9
"""Relative margin of a bound against rounding (of the bound and of ``E_v``)."""


def blocks(col_h: np.ndarray, col_k0: np.ndarray, vx: np.ndarray, vy: np.ndarray, size: int = BLOCK) -> dict:
    """The blocks of the candidate window's columns (half-heights ``col_h``, first ``k`` ``col_k0``):
    column ``c``'s are ``col_q0[c]..col_q0[c+1]-1``; per block its column, offset in the column, length,
    ``vx`` and the ``vy`` of its ends."""
    j, n, q0 = [], [], [0]
    for h in col_h:
        for j0 in range(0, 2 * int(h) + 1, size):
            j.append(j0)
            n.append(min(size, 2 * int(h) + 1 - j0))
        q0.append(len(j))
    j, n, q0 = (np.array(x, np.int64) for x in (j, n, q0))
    k = np.repeat(np.asarray(col_k0, np.int64), np.diff(q0)) + j
    return dict(col_q0=q0, blk_c=np.repeat(np.arange(len(col_h)), np.diff(q0)), blk_j=j, blk_n=n, blk_vx=np.ascontiguousarray(vx[k]), blk_ya=np.ascontiguousarray(vy[k]),
                blk_yb=np.ascontiguousarray(vy[k + n - 1]))  # fmt: skip


@njit(cache=True, nogil=True)
def block_bounds(vx_, ya_, yb_, ux, uy, dgr, pvx, pvy, b0, b1, rest, out):
    """A lower bound of ``E_v = b0 E_goal + b1 E_smth + rest`` over each block (``vx_``, ``vy`` from
    ``ya_`` to ``yb_``) into ``out``; ``(ux, uy) = goal - r``; ``rest`` bounds the other terms (with
    their weights). The weights' signs pick the ends outside the loop (it then vectorises)."""
    s0, s1 = b0 >= 0.0, b1 >= 0.0
    for q in range(len(vx_)):
        vx, ya, yb = vx_[q], ya_[q], yb_[q]
        dx = vx - pvx
        dya, dyb = ya - pvy, yb - pvy
        y = max(0.0, max(dya, -dyb)) if s1 else max(abs(dya), abs(dyb))  # |vy - pvy|: least, largest
        gx = vx - ux
        ga, gb = ya - uy, yb - uy
        z = max(0.0, max(ga, -gb)) if s0 else max(abs(ga), abs(gb))  # the same for |r + v - goal|
        g = math.sqrt(gx * gx + z * z) - dgr
        out[q] = (b0 * (abs(g) * g) + b1 * (dx * dx + y * y)) + rest


@njit(cache=True, nogil=True)
def evaluate_runs(dg_tab, ec_tab, ny, base, col_vx, col_h, col_k0, cvy, col_q0, bj, bn, dgr, pvx, pvy, b0, b1, b2,
                  bound, thr, Erep, brep, has_rep, Eatt, batt, has_att, Eg, Ec, Ev, run_k, run_n):  # fmt: skip
    """``E_v`` (Eq. 1-5 by the arithmetic of :func:`~pathplan_cli.fast.step.energy_window`, then
    the interaction columns as ``loop.episodes`` adds them) of each column's run from its first to
    its last block whose ``bound`` is not above ``thr`` (a NaN bound counts as not above); the runs'
    first ``k`` and length into ``run_k``, ``run_n``. Returns the number of runs."""
    nr = 0
    for c in range(len(col_h)):
        lo, hi = -1, -1
        for q in range(col_q0[c], col_q0[c + 1]):
            ok = not (bound[q] > thr)
            lo = q if (ok and lo < 0) else lo
            hi = q if ok else hi
        if lo < 0:
            continue
        j0, j1 = bj[lo], bj[hi] + bn[hi]
        dx = col_vx[c] - pvx
        dx2 = dx * dx
        k0 = np.uint64(col_k0[c] + j0)
        cb = np.uint64(base + c * ny - col_h[c] + j0)
        for j in range(np.uint64(j1 - j0)):
            g = dg_tab[cb + j] - dgr
            dy = cvy[k0 + j] - pvy
            eg = abs(g) * g
            es = dx2 + dy * dy
            eclsn = ec_tab[cb + j]
            Eg[k0 + j] = eg
            Ec[k0 + j] = eclsn
            Ev[k0 + j] = eg * b0 + es * b1 + eclsn * b2
        if has_rep or has_att:
            for k in range(k0, k0 + np.uint64(j1 - j0)):
                if has_rep:
                    Ev[k] = Ev[k] + Erep[k] * brep
                if has_att:
                    Ev[k] = Ev[k] + Eatt[k] * batt
        run_k[nr] = k0
        run_n[nr] = j1 - j0
        nr += 1
    return nr


@njit(cache=True, nogil=True)
def min_runs(Ev, run_k, run_n, nr):
    """``min Ev`` over the runs (4 lanes per run; exact)."""
    m0 = m1 = m2 = m3 = np.inf
    for r in range(nr):
        k, n = np.uint64(run_k[r]), np.uint64(run_n[r])
        end = k + n
        while k + np.uint64(4) <= end:
            e0, e1, e2, e3 = Ev[k], Ev[k + 1], Ev[k + 2], Ev[k + 3]
            m0 = e0 if e0 < m0 else m0
            m1 = e1 if e1 < m1 else m1
            m2 = e2 if e2 < m2 else m2
            m3 = e3 if e3 < m3 else m3
            k += np.uint64(4)
        while k < end:
            e0 = Ev[k]
            m0 = e0 if e0 < m0 else m0
            k += np.uint64(1)
    return min(min(m0, m1), min(m2, m3))


@njit(cache=True, nogil=True)
def survivors_runs(run_k, run_n, nr, Ev, m, dcut, ks, d):
    """:func:`~pathplan_cli.fast.step.survivors` over the runs only (ascending ``k``)."""
    cnt = np.uint64(0)
    for r in range(nr):
        for k in range(np.uint64(run_k[r]), np.uint64(run_k[r] + run_n[r])):
            dk = Ev[k] - m
            ks[cnt] = k
            d[cnt] = dk
            cnt += np.uint64(dk <= dcut)
    for j in range(cnt, cnt + np.uint64(4)):
        ks[j] = 0
        d[j] = np.inf
    return np.int64(cnt)


@njit(cache=True, nogil=True)
def least_block(dg_tab, ec_tab, ny, base, col_vx, col_h, col_k0, cvy, blk_c, bj, bn, dgr, pvx, pvy, b0, b1, b2,
                bound, Erep, brep, has_rep, Eatt, batt, has_att):  # fmt: skip
    """The least ``E_v`` of a block with the least bound: an upper bound of ``min E_v``."""
    nb = len(bj)
    m0 = m1 = m2 = m3 = np.inf
    for q in range(0, nb - 3, 4):
        e0, e1, e2, e3 = bound[q], bound[q + 1], bound[q + 2], bound[q + 3]
        m0 = e0 if e0 < m0 else m0
        m1 = e1 if e1 < m1 else m1
        m2 = e2 if e2 < m2 else m2
        m3 = e3 if e3 < m3 else m3
    for q in range(nb - nb % 4, nb):
        m0 = bound[q] if bound[q] < m0 else m0
    mb = min(min(m0, m1), min(m2, m3))
    best = 0
    for q in range(nb):
        if bound[q] == mb:
            best = q
            break
    c = blk_c[best]
    dx = col_vx[c] - pvx
    dx2 = dx * dx
    k0 = col_k0[c] + bj[best]
    cb = base + c * ny - col_h[c] + bj[best]
    m = np.inf
    for j in range(bn[best]):
        g = dg_tab[cb + j] - dgr
        dy = cvy[k0 + j] - pvy
        e = (abs(g) * g) * b0 + (dx2 + dy * dy) * b1 + ec_tab[cb + j] * b2
        if has_rep:
            e = e + Erep[k0 + j] * brep
        if has_att:
            e = e + Eatt[k0 + j] * batt
        m = e if e < m else m
    return m


@njit(cache=True, nogil=True)
def energy_at(dg_tab, ec_tab, ny, base, col_vx, col_h, col_k0, cvy, step, nv, vx, vy, dgr, pvx, pvy, b0, b1, b2,
              Erep, brep, has_rep, Eatt, batt, has_att):  # fmt: skip
    """``E_v`` of the candidate ``(vx, vy)``, by the arithmetic of :func:`evaluate_runs`; NaN if it is
    not a candidate."""
    cx, cy = round(vx / step), round(vy / step)
    if not (cx * step == vx and cy * step == vy and abs(cx) <= nv):
        return np.nan
    c = cx + nv
    if abs(cy) > col_h[c]:
        return np.nan
    k = col_k0[c] + col_h[c] + cy
    cell = base + c * ny + cy
    dx = col_vx[c] - pvx
    g = dg_tab[cell] - dgr
    dy = cvy[k] - pvy
    e = (abs(g) * g) * b0 + (dx * dx + dy * dy) * b1 + ec_tab[cell] * b2
    if has_rep:
        e = e + Erep[k] * brep
    if has_att:
        e = e + Eatt[k] * batt
    return e


@njit(cache=True, nogil=True)
def passing(bound, nblk, thr):
    """How many of the ``nblk`` blocks :func:`evaluate_runs` would take at ``thr`` (NaN bounds count)."""
    n = 0
    for q in range(nblk):
        n += not (bound[q] > thr)
    return n
