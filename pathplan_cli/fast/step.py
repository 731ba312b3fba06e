"""One step of the compiled rollout, mirroring the loop body of :func:`pathplan_cli.core.episode.rollout`.

Reference: ``scene.terms`` and ``energy`` (:mod:`pathplan_cli.core.objective`, Eq. 1-5),
``boltzmann_weights`` and ``sample`` (:mod:`pathplan_cli.core.policy`, Eq. 7). Here, in
order: ``E_v`` of all K candidates from the table window (contiguous per column of
``vx``), its minimum, the *survivors* (``(E_v - min)/T <= EXP_CUT``; the others have
weight < e^-EXP_CUT and are dropped), their terms and weights, lane-wise sums over
them, and the inverse-CDF draw among them. Only about a quarter of fig1's
candidates survive.

Deviations from the reference, all at the level of floating-point rounding:

* ``exp`` is a compiled polynomial (Cody-Waite reduction, degree-13 Taylor by
  Estrin's scheme, ~2 ulp) that vectorises, on ``d * (1/T)`` rather than
  ``d / T`` (NumPy's own ``exp`` is not libm's on AVX-512 machines either).
  Candidates with exponent above ``EXP_CUT`` = 40 get weight 0 without an ``exp``.
* Sums over candidates (``sum w``, ``sum w E_k``) run in 4 lanes, not in NumPy's
  order; the inverse-CDF draw walks sums of blocks of 4, then the block.

``E_v`` itself, its minimum and the comparison with ``u * total`` use no
fast-math and no FMA contraction, and ``E_v`` is formed in the order of
:func:`~pathplan_cli.core.objective.energy`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pathplan_cli import planar
from pathplan_cli.fast.structs import LANES

EXP_CUT = 40.0
"""Candidates with ``(E_v - min E_v)/T > EXP_CUT`` get weight 0 and no ``exp``: their
weights are < e^-40 = 4e-18 each against the best one's 1, so all K = 709 of
fig1 together move the sum of weights (>= 1) by < 3e-15 relative."""

_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # fdlibm: low 21 bits zero, so n * _LN2_HI is exact
_LN2_LO = 1.90821492927058770002e-10
_EXP_BIAS = 6755399441055744.0 + 1023.0  # 1.5 * 2^52 + the exponent bias: n + this is exact for |n| < 2^50


@njit(cache=True, nogil=True)
def energy_window(dg_tab, ec_tab, ny, base, dgr, pvx, pvy, b0, b1, b2, col_vx, col_h, col_k0, cvy, Eg, Ec, Ev):
    """Eq. (1)-(5) for all K candidates from table cells ``base + c*ny + j`` (column ``c`` of the
    candidate window, ``j`` in ``[-h_c, h_c]``): the goal and collision terms into ``Eg, Ec``
    (``E_smth`` is recomputed where needed, :func:`e_smth`), ``E_v`` into ``Ev`` (K,), in the order
    of ``objective.energy``."""
    # Unsigned indices: numba then emits no negative-index wraparound, and the loop vectorises.
    for c in range(len(col_h)):
        dx = col_vx[c] - pvx
        dx2 = dx * dx
        h = col_h[c]
        k0 = np.uint64(col_k0[c])
        cb = np.uint64(base + c * ny - h)
        for j in range(np.uint64(2 * h + 1)):
            g = dg_tab[cb + j] - dgr  # Eq. (3)
            dy = cvy[k0 + j] - pvy
            eg = abs(g) * g  # Eq. (2): sgn(G) G^2
            es = dx2 + dy * dy  # Eq. (4): |v - v_prev|^2
            eclsn = ec_tab[cb + j]  # Eq. (5), tabulated
            Eg[k0 + j] = eg
            Ec[k0 + j] = eclsn
            Ev[k0 + j] = eg * b0 + es * b1 + eclsn * b2  # Eq. (1)


@njit(cache=True, nogil=True)
def lookup(dg_tab, ec_tab, lo, nx, ny, jx, jy, x, y, gx, gy, D_clsn):
    """(goal distance, E_clsn) at lattice point ``(jx, jy)`` = position ``(x, y)`` of the robot whose
    table starts at ``lo`` of the flat tables, on or off the table."""
    if 0 <= jx < nx and 0 <= jy < ny:
        return dg_tab[lo + jx * ny + jy], ec_tab[lo + jx * ny + jy]
    return math.hypot(gx - x, gy - y), D_clsn  # off the table = outside the arena: Dist 0


@njit(cache=True, nogil=True)
def dist_at(dist_tab, lo, nx, ny, jx, jy):
    """Tabulated ``Dist`` at lattice point ``(jx, jy)`` of the table at ``lo``; 0 off the table (outside the arena)."""
    if 0 <= jx < nx and 0 <= jy < ny:
        return dist_tab[lo + jx * ny + jy]
    return 0.0


@njit(cache=True, nogil=True)
def terms_slow(dg_tab, ec_tab, lo, nx, ny, ix, iy, rx, ry, gx, gy, D_clsn, dgr, pvx, pvy, b0, b1, b2,
               cix, ciy, cvx, cvy, Eg, Ec, Ev):  # fmt: skip
    """Terms and E_v candidate by candidate, for a window that leaves the table."""
    for k in range(len(cix)):
        dg, ec = lookup(dg_tab, ec_tab, lo, nx, ny, ix + cix[k], iy + ciy[k], rx + cvx[k], ry + cvy[k], gx, gy, D_clsn)
        g = dg - dgr
        dx = cvx[k] - pvx
        dy = cvy[k] - pvy
        Eg[k] = abs(g) * g
        Ec[k] = ec
        Ev[k] = Eg[k] * b0 + (dx * dx + dy * dy) * b1 + Ec[k] * b2


@njit(cache=True, nogil=True)
def min_lanes(Ev):
    """``min Ev`` over ``Ev`` padded with +inf to a multiple of LANES (8 independent lanes; exact)."""
    m0 = m1 = m2 = m3 = m4 = m5 = m6 = m7 = np.inf
    for o in range(np.uint64(0), np.uint64(len(Ev)), np.uint64(LANES)):
        e0, e1, e2, e3 = Ev[o], Ev[o + 1], Ev[o + 2], Ev[o + 3]
        e4, e5, e6, e7 = Ev[o + 4], Ev[o + 5], Ev[o + 6], Ev[o + 7]
        m0 = e0 if e0 < m0 else m0
        m1 = e1 if e1 < m1 else m1
        m2 = e2 if e2 < m2 else m2
        m3 = e3 if e3 < m3 else m3
        m4 = e4 if e4 < m4 else m4
        m5 = e5 if e5 < m5 else m5
        m6 = e6 if e6 < m6 else m6
        m7 = e7 if e7 < m7 else m7
    return min(min(min(m0, m1), min(m2, m3)), min(min(m4, m5), min(m6, m7)))


@njit(cache=True, nogil=True)
def survivors(Ev, K, m, dcut, ks, d):
    """Indices ``k`` (ascending) with ``d = Ev[k] - m <= dcut`` into ``ks``, their ``d`` into ``d``,
    then 4 slots of padding (``k = 0``, ``d = inf``: weight 0); returns their number (branch-free:
    every slot is written, the count decides)."""
    cnt = np.uint64(0)
    for k in range(np.uint64(K)):
        dk = Ev[k] - m
        ks[cnt] = k
        d[cnt] = dk
        cnt += np.uint64(dk <= dcut)
    for j in range(cnt, cnt + np.uint64(4)):
        ks[j] = 0
        d[j] = np.inf
    return np.int64(cnt)


@njit(cache=True, nogil=True)
def weights(d, inv_T, n, w, wbits, wscale):
    """Unnormalised Boltzmann weights ``w = exp(-d/T)`` (Eq. 7) for ``d[:n] = E_v - min E_v``,
    ``d/T`` in ``[0, ~EXP_CUT]``; 0 where ``d`` is inf (padding). ``d * (1/T)`` rather than
    ``d / T``: at most 1 ulp in the exponent, < 5e-15 relative in ``w``.

    A branch-free exp that vectorises: ``exp(x) = 2^n exp(r)``, ``|r| <= ln2/2``,
    degree-13 Taylor polynomial (truncation < 5e-18; ~2 ulp in all); ``2^n`` is built from its
    bits: ``n + 1.5 * 2^52 + 1023`` in ``wscale`` (float64) holds ``n + 1023`` in its low bits, which
    ``wbits`` (its int64 view) shifts into the exponent (AVX2 has no packed float64 -> int64).
    """
    for k in range(np.uint64(n)):
        yk = d[k] * inv_T
        x = -min(yk, 2.0 * EXP_CUT)
        nf = np.floor(x * _LOG2E + 0.5)
        r = (x - nf * _LN2_HI) - nf * _LN2_LO
        # exp(r) = sum_i r^i / i!, i <= 13, by Estrin's scheme (short dependency chains)
        r2 = r * r
        r4 = r2 * r2
        q0 = (1.0 + r) + (1.0 / 2.0 + r * (1.0 / 6.0)) * r2
        q1 = (1.0 / 24.0 + r * (1.0 / 120.0)) + (1.0 / 720.0 + r * (1.0 / 5040.0)) * r2
        q2 = (1.0 / 40320.0 + r * (1.0 / 362880.0)) + (1.0 / 3628800.0 + r * (1.0 / 39916800.0)) * r2
        q3 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0)
        p = (q0 + q1 * r4) + (q2 + q3 * r4) * (r4 * r4)
        wscale[k] = nf + _EXP_BIAS  # bits: those of 1.5 * 2^52, plus n + 1023 in the low bits
        w[k] = p if yk <= 2.0 * EXP_CUT else 0.0
    for k in range(np.uint64(n)):
        wbits[k] <<= 52  # (n + 1023) << 52, the high bits shifted out: 2^n
    for k in range(np.uint64(n)):
        w[k] *= wscale[k]


@njit(cache=True, nogil=True)
def e_smth(cvx, cvy, k, pvx, pvy):
    """Eq. (4), ``|v_k - v_prev|^2``, with the arithmetic of :func:`energy_window` (so the same value)."""
    dx = cvx[k] - pvx
    dy = cvy[k] - pvy
    return dx * dx + dy * dy


@njit(cache=True, nogil=True)
def sums(w, ks, Eg, Ec, cvx, cvy, pvx, pvy, nb, blk):
    """4-lane sums over ``4 * nb`` survivors ``ks`` (padding has w = 0), the terms read from the K
    candidates' ``Eg, Ec`` and ``E_smth`` recomputed (:func:`e_smth`).

    Fills ``blk[:nb]`` with the sums of blocks of 4 weights; returns
    ``(sum w, sum w Eg, sum w Es, sum w Ec)``.
    """
    a0 = a1 = a2 = a3 = 0.0
    g0 = g1 = g2 = g3 = 0.0
    s0 = s1 = s2 = s3 = 0.0
    c0 = c1 = c2 = c3 = 0.0
    for i in range(np.uint64(nb)):
        o = np.uint64(4) * i
        w0, w1, w2, w3 = w[o], w[o + 1], w[o + 2], w[o + 3]
        k0, k1, k2, k3 = ks[o], ks[o + 1], ks[o + 2], ks[o + 3]
        a0 += w0
        a1 += w1
        a2 += w2
        a3 += w3
        g0 += w0 * Eg[k0]
        g1 += w1 * Eg[k1]
        g2 += w2 * Eg[k2]
        g3 += w3 * Eg[k3]
        s0 += w0 * e_smth(cvx, cvy, k0, pvx, pvy)
        s1 += w1 * e_smth(cvx, cvy, k1, pvx, pvy)
        s2 += w2 * e_smth(cvx, cvy, k2, pvx, pvy)
        s3 += w3 * e_smth(cvx, cvy, k3, pvx, pvy)
        c0 += w0 * Ec[k0]
        c1 += w1 * Ec[k1]
        c2 += w2 * Ec[k2]
        c3 += w3 * Ec[k3]
        blk[i] = (w0 + w1) + (w2 + w3)
    return (a0 + a1) + (a2 + a3), (g0 + g1) + (g2 + g3), (s0 + s1) + (s2 + s3), (c0 + c1) + (c2 + c3)


@njit(cache=True, nogil=True)
def draw(w, blk, nb, n, target):
    """Inverse-CDF draw (``policy.sample``) among ``n`` compacted weights: the first ``j``
    whose cumulative weight exceeds ``target = u * total``, walking block sums, then the block."""
    c = 0.0
    for i in range(nb):
        nxt = c + blk[i]
        if nxt > target or i == nb - 1:
            last = -1
            for j in range(4 * i, min(4 * i + 4, n)):
                if w[j] > 0.0:
                    c += w[j]
                    last = j
                    if c > target:
                        return j
            if last >= 0:
                return last  # rounding: the block sum exceeded target, the running sum did not
        c = nxt
    return n - 1


@njit(cache=True, nogil=True)
def first_min(Ev, K, m):
    """The first ``k < K`` with ``Ev[k] == m`` (``np.argmin`` when ``m = min Ev``, ``policy.argmin``);
    -1 if none (``m`` not finite: ``E_v`` overflowed), and -1 too if any ``Ev[k]`` is NaN."""
    bad = 0.0
    for k in range(K):
        bad += Ev[k] * 0.0  # NaN if any E_v is inf or NaN
    if bad != 0.0 or not math.isfinite(m):
        return -1
    for k in range(K):
        if Ev[k] == m:
            return k
    return -1


seg_distance = njit(cache=True, nogil=True)(planar.point_segment_distance)


@njit(cache=True, nogil=True)
def robot_gap(pred, rx, ry, nx_, ny_, pjx, pjy, ujx, ujy):
    """Distance of robot ``i``'s candidate position ``(nx_, ny_)`` to robot ``j`` at ``(pjx, pjy)``: between
    the centres, or (``pred``) the closest approach of ``r_i -> r'`` and ``p_j -> p_j + u_j`` (the reference's
    ``repulsion_term``, in its arithmetic)."""
    if pred:
        return seg_distance(0.0, 0.0, rx - pjx, ry - pjy, nx_ - (pjx + ujx), ny_ - (pjy + ujy))
    return math.hypot(nx_ - pjx, ny_ - pjy)


@njit(cache=True, nogil=True)
def interaction(i, rx, ry, px, py, ux, uy, rho, inter, cand, Erep, Eatt):
    """Repulsion and attraction (:mod:`pathplan_cli.core.interaction`) of robot ``i``'s K candidates
    ``cand`` (:class:`~pathplan_cli.fast.structs.Candidates`) against the others at ``(px, py)`` (their
    positions at t), into ``Erep``, ``Eatt``; with ``inter[5]`` (predictive) the repulsion's gap is the
    closest approach against their predicted steps ``(ux, uy)``. Returns how many robots it visited.

    Without the attraction, a robot ``j`` counts only for the candidates that bring robot ``i``'s
    disc within ``reach = L_rr + rho_i + rho_j`` of it: beyond, the repulsion is ``-L_rr^2`` whatever
    the rounding (the reference's ``min(gap, L_rr)``). Plain: a robot farther than ``v_max + reach`` is
    skipped, and of a near one only the candidates in the box of lattice velocities around the disc
    ``|r_i + v - p_j| <= reach`` are visited. Predictive: with ``c = p_j - r_i`` and ``w = v - u_j``
    (``|w| <= W = v_max + |u_j|``) the step comes within ``reach`` iff ``|s w - c| < reach`` for some
    ``s`` in ``[0, 1]``, i.e. ``w`` lies in a disc ``B(lam c, lam reach)``, ``1 <= lam <= W / (|c| - reach)``:
    a robot farther than ``W + reach`` is skipped, one within ``reach`` has every candidate visited, and
    otherwise the candidates in the box of those discs, shifted by ``u_j``. Every bound has a margin of 1e-6.
    Each robot step costs about ``K + (near robots) x (box / s)^2``, not ``K x R``. The minimum over robots
    is exact in any order, so the result is the reference's. The attraction sums over every robot and
    candidate."""
    R = len(px)
    K = len(cand.vx)
    L_rr, D_rr, d_0 = inter[1], inter[2], inter[4]
    pred = inter[5] > 0
    cvx, cvy = cand.vx, cand.vy
    if inter[3] > 0:  # the attraction: every robot, every candidate
        for k in range(K):
            nx_ = rx + cvx[k]
            ny_ = ry + cvy[k]
            g = np.inf
            a = 0.0
            for j in range(R):
                if j == i:
                    continue
                d = math.hypot(nx_ - px[j], ny_ - py[j])
                dr = robot_gap(pred, rx, ry, nx_, ny_, px[j], py[j], ux[j], uy[j]) if pred else d
                g = min(g, dr - (rho[i] + rho[j]))
                x = max(d - d_0, 0.0)
                a += x * x
            Erep[k] = D_rr if g <= 0.0 else -(min(g, L_rr) * min(g, L_rr))
            Eatt[k] = a
        return R - 1
    s, nv, col_h, col_k0 = cand.step, cand.nv, cand.col_h, cand.col_k0
    for k in range(K):
        Erep[k] = np.inf  # the smallest gap so far
        Eatt[k] = 0.0
    visited = 0
    for j in range(R):
        if j == i:
            continue
        gap0 = rho[i] + rho[j]
        reach = L_rr + gap0
        box = reach * (1.0 + 1e-6) + 1e-6
        cx, cy = px[j] - rx, py[j] - ry  # robot j from robot i: the disc's centre in velocity space
        if not pred:
            if math.hypot(cx, cy) - cand.v_max > box:
                continue
            visited += 1
            for c in range(max(math.ceil((cx - box) / s), -nv), min(math.floor((cx + box) / s), nv) + 1):
                h = col_h[c + nv]
                k0 = col_k0[c + nv] + h
                for iy in range(max(math.ceil((cy - box) / s), -h), min(math.floor((cy + box) / s), h) + 1):
                    k = k0 + iy
                    dx = (rx + cvx[k]) - px[j]
                    dy = (ry + cvy[k]) - py[j]
                    if dx * dx + dy * dy <= reach * reach * (1.0 + 1e-9):  # hypot (the reference's) only here
                        Erep[k] = min(Erep[k], math.hypot(dx, dy) - gap0)
            continue
        dc = math.hypot(cx, cy)
        W = (cand.v_max + math.hypot(ux[j], uy[j])) * (1.0 + 1e-6) + 1e-6
        if dc - W > box:
            continue
        visited += 1
        lam = W / (dc - box) * (1.0 + 1e-6) if dc > box else np.inf
        if lam < 1e6:  # the box of B(lam c, lam box) over lam in [1, lam], in candidate velocities v = w + u_j
            xlo = min(cx - box, lam * (cx - box)) + ux[j]
            xhi = max(cx + box, lam * (cx + box)) + ux[j]
            ylo = min(cy - box, lam * (cy - box)) + uy[j]
            yhi = max(cy + box, lam * (cy + box)) + uy[j]
            c_lo, c_hi = max(math.ceil(xlo / s), -nv), min(math.floor(xhi / s), nv)
        else:  # within reach now (or nearly): every candidate
            ylo, yhi = -np.inf, np.inf
            c_lo, c_hi = -nv, nv
        for c in range(c_lo, c_hi + 1):
            h = col_h[c + nv]
            k0 = col_k0[c + nv] + h
            j_lo = -h if ylo < -h * s else max(math.ceil(ylo / s), -h)
            j_hi = h if yhi > h * s else min(math.floor(yhi / s), h)
            for iy in range(j_lo, j_hi + 1):
                k = k0 + iy
                d = robot_gap(True, rx, ry, rx + cvx[k], ry + cvy[k], px[j], py[j], ux[j], uy[j])
                Erep[k] = min(Erep[k], d - gap0)
    for k in range(K):
        g = Erep[k]
        Erep[k] = D_rr if g <= 0.0 else -(min(g, L_rr) * min(g, L_rr))
    return visited
