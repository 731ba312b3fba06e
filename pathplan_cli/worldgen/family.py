"""The parametrised families of candidate worlds of the Fig. 1 search (docs/world-search.md:
scripts/search_world.py and scripts/search_fig3.py).

A member is a dict of parameters; :func:`family` turns it into a world dict (YAML-ready),
:func:`sample_params` draws one at random (the first search's square rooms), :func:`sample_room` one of
the second search's rooms, :func:`perturb` a neighbour for a local search.
"""

from __future__ import annotations

import json
import math

import numpy as np


def family(p: dict) -> dict:
    """A walled room, start lower left, goal upper right, a sharp triangular spike whose tip sits near
    the straight start-goal line at fraction ``f`` of the way, and a few boxes and discs off the line.

    p: W, H, sx, sy, gx, gy, vmax, gr, v0, f, off, ang, slen, swid, boxes [(fx, off, w, h)], discs [(fx, off, r)].
    """
    W, H = p["W"], p["H"]
    s = np.array([p["sx"], p["sy"]], float)
    g = np.array([p["gx"], p["gy"]], float)
    u = (g - s) / np.linalg.norm(g - s)
    n = np.array([-u[1], u[0]])
    obs = []
    for fx, off, w, h in p.get("boxes", []):
        c = s + fx * (g - s) + off * n
        obs.append(
            {
                "type": "rectangle",
                "min": [round(c[0] - w / 2), round(c[1] - h / 2)],
                "max": [round(c[0] + w / 2), round(c[1] + h / 2)],
            }
        )
    for fx, off, r in p.get("discs", []):
        c = s + fx * (g - s) + off * n
        obs.append({"type": "circle", "center": [round(c[0]), round(c[1])], "radius": r})
    if p.get("slen", 0) > 0:
        tip = s + p["f"] * (g - s) + p["off"] * n
        side = 1.0 if p["off"] >= 0 else -1.0
        a = math.radians(p["ang"])  # 0: the spike points straight at the line, body on the `side` of it
        d = side * (math.cos(a) * n + math.sin(a) * u)
        base = tip + p["slen"] * d
        q = np.array([-d[1], d[0]]) * p["swid"] / 2
        obs.append(
            {"type": "polygon", "vertices": [[round(v[0], 1), round(v[1], 1)] for v in (tip, base + q, base - q)]}
        )
    d = {
        "name": "candidate",
        "description": "search_world.py family member",
        "arena": {"width": W, "height": H},
        "start": [int(p["sx"]), int(p["sy"])],
        "goal": [int(p["gx"]), int(p["gy"])],
        "initial_velocity": list(p.get("v0", [0, 0])),
        "goal_radius": p["gr"],
        "robot_radius": 0,
        "candidates": {"v_max": p["vmax"], "step": 1},
        "max_steps": p.get("max_steps", 100),
        "obstacles": obs,
    }
    return json.loads(json.dumps(d, default=float))  # plain floats (YAML-safe)


def sample_params(rng: np.random.Generator) -> dict:
    vmax = int(rng.choice([10, 12, 15]))
    m = int(rng.integers(20, 31))
    steps = rng.uniform(16, 21)  # straight-line steps start -> goal at v_max
    A = int(round(steps * vmax / math.sqrt(2) + 2 * m))
    p = {"W": A, "H": A, "sx": m, "sy": m, "gx": A - m, "gy": A - m, "vmax": vmax, "gr": int(rng.integers(2, 9))}
    k = int(rng.integers(1, 4))
    p["v0"] = [k, k]  # a push toward the goal: from rest the candidates tie (docs/model.md)
    p.update(
        f=float(rng.uniform(0.6, 0.88)),
        off=float(rng.uniform(-10, 10)),
        ang=float(rng.uniform(-50, 50)),
        slen=float(rng.uniform(25, 70)),
        swid=float(rng.uniform(5, 16)),
    )
    p["boxes"] = [
        (
            float(rng.uniform(0.15, 0.8)),
            float(rng.choice([-1, 1]) * rng.uniform(15, 60)),
            float(rng.uniform(20, 50)),
            float(rng.uniform(20, 50)),
        )
        for _ in range(int(rng.integers(1, 4)))
    ]
    p["discs"] = [
        (float(rng.uniform(0.2, 0.85)), float(rng.choice([-1, 1]) * rng.uniform(15, 50)), float(rng.uniform(8, 20)))
        for _ in range(int(rng.integers(0, 3)))
    ]
    return p


def perturb(p: dict, rng: np.random.Generator, sigma: float) -> dict:
    """A neighbour of ``p`` for a local search: every continuous parameter jittered (sigma ~ 1: a few units)."""
    q = json.loads(json.dumps(p))
    q["gr"] = float(np.clip(round(q["gr"] + sigma * rng.normal(0, 0.7), 1), 1.0, 10.0))
    if "gr_range" in q:
        q["gr"] = round(float(rng.uniform(*q["gr_range"])), 1)
    if "v0_choices" in q:
        q["v0"] = list(q["v0_choices"][int(rng.integers(len(q["v0_choices"])))])
    q["f"] = float(np.clip(q["f"] + sigma * rng.normal(0, 0.02), 0.4, 0.95))
    q["off"] = float(q["off"] + sigma * rng.normal(0, 2.0))
    q["ang"] = float(q["ang"] + sigma * rng.normal(0, 8.0))
    q["slen"] = 0.0 if q["slen"] == 0 else float(max(10.0, q["slen"] + sigma * rng.normal(0, 6.0)))
    if q.get("move_goal"):
        q["gx"] = int(np.clip(q["gx"] + round(sigma * rng.normal(0, 2.0)), 16, q["W"] - 16))
        q["gy"] = int(np.clip(q["gy"] + round(sigma * rng.normal(0, 2.0)), 16, q["H"] - 16))
    q["swid"] = float(np.clip(q["swid"] + sigma * rng.normal(0, 2.0), 2.0, 30.0))
    q["boxes"] = [
        [
            fx + sigma * rng.normal(0, 0.02),
            off + sigma * rng.normal(0, 3),
            max(5, w + sigma * rng.normal(0, 3)),
            max(5, h + sigma * rng.normal(0, 3)),
        ]
        for fx, off, w, h in q["boxes"]
    ]
    q["discs"] = [
        [fx + sigma * rng.normal(0, 0.02), off + sigma * rng.normal(0, 3), max(3, r + sigma * rng.normal(0, 2))]
        for fx, off, r in q["discs"]
    ]
    return q


def sample_room(rng: np.random.Generator) -> dict:
    """A member of the second family (docs/world-search.md, "Fig. 3's shape"): a room of about
    435 x 345, the robot at rest within L = 15 of two walls (so that at b0 the wall's repulsion
    breaks the tie between moving at the goal and standing still, docs/model.md section 10), the
    goal 230-330 away, one acute triangular spike whose tip is near the start-goal line, at most
    one box and one disc beside it, ``v_max`` 10-15, goal radius 2-10."""
    W, H = int(rng.integers(400, 471)), int(rng.integers(310, 381))
    sx, sy = int(rng.integers(5, 15)), int(rng.integers(5, 15))
    D, th = rng.uniform(230, 330), math.radians(rng.uniform(20, 65))
    gx = int(np.clip(round(sx + D * math.cos(th)), 20, W - 20))
    gy = int(np.clip(round(sy + D * math.sin(th)), 20, H - 20))
    p = {"W": W, "H": H, "sx": sx, "sy": sy, "gx": gx, "gy": gy, "v0": [0, 0]}
    p["vmax"] = int(rng.choice([10, 12, 15]))
    p["gr"] = round(float(rng.uniform(2, 10)) * 2) / 2
    p.update(
        f=float(rng.uniform(0.35, 0.85)),
        off=float(rng.uniform(-12, 12)),
        ang=float(rng.uniform(-40, 40)),
        slen=float(rng.uniform(30, 120)),
        swid=float(rng.uniform(4, 20)),
    )
    p["boxes"] = [
        (float(rng.uniform(0.2, 0.8)), float(rng.choice([-1, 1]) * rng.uniform(20, 70)), float(rng.uniform(20, 60)),
         float(rng.uniform(20, 60)))
        for _ in range(int(rng.integers(0, 2)))
    ]  # fmt: skip
    p["discs"] = [
        (float(rng.uniform(0.2, 0.85)), float(rng.choice([-1, 1]) * rng.uniform(20, 60)), float(rng.uniform(8, 25)))
        for _ in range(int(rng.integers(0, 2)))
    ]
    return p
