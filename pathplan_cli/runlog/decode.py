"""``/episode`` messages -> one NumPy row of scalars per episode.

Messages written by :func:`schema.encode_batch` begin with its fixed-width
head (fields 1-12, every tag byte in its place; 149 bytes for a robot alone, more
with a team's interaction weights); those heads are read as one NumPy structured
array. Any other valid encoding of ``pathplan.Episode`` (a team's messages before the
bulk encoder wrote them, another writer's) goes through the protobuf class, and so
does every message in :func:`rows_protobuf`, the plain definition the fast path is
tested against.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.runlog import schema

SCALARS = np.dtype(
    [
        ("index", "<i8"),
        ("steps", "<i8"),
        ("arrived", "?"),
        ("arrival_time", "<i8"),
        ("n_collisions", "<i8"),
        ("min_clearance", "<f8"),
        ("R", "<f8"),
        ("R_time", "<f8"),
        ("R_dist", "<f8"),
        ("b_before", "<f8", (3,)),
        ("b_after", "<f8", (3,)),
        ("eligibility", "<f8", (3,)),
        ("interaction_b_before", "<f8", (2,)),
        ("interaction_b_after", "<f8", (2,)),
        ("file", "<i4"),
    ]
)
"""``interaction_b_*``: a team's ``(b_rep, b_att)`` (0 where absent, and for one robot)."""
_TERMS = ("b_before", "b_after", "eligibility")


def _layout(terms: tuple[str, ...]) -> tuple[np.dtype, np.ndarray, np.ndarray]:
    """A head with the weight columns ``terms``: its dtype, which of its bytes are tags and length
    prefixes, and their values."""
    dt = schema.head_dtype(len(terms))
    probe = np.zeros(1, dt)
    mask = np.zeros(dt.itemsize, bool)
    for name, tag in schema.head_tags(terms).items():
        probe[name] = tag
        mask[dt.fields[name][1]] = True
    return dt, mask, probe.view(np.uint8)[mask]


_LAYOUTS = [(terms, *_layout(terms)) for terms in schema.HEAD_TERMS]


def parse(data: bytes):
    """One ``pathplan.Episode`` message."""
    m = schema.EpisodeMessage()
    m.ParseFromString(data)
    return m


def _empty(m: int, fid: int) -> np.ndarray:
    rows = np.zeros(m, SCALARS)
    rows["file"] = fid
    return rows


def _fill_protobuf(rows: np.ndarray, datas: list[bytes], which: list[int]) -> np.ndarray:
    """``rows[i]`` from message ``datas[i]`` through the protobuf class, for ``i`` in ``which``;
    returns which of them parsed."""
    good = np.ones(len(which), bool)
    for j, i in enumerate(which):
        try:
            msg = parse(datas[i])
        except Exception:  # noqa: BLE001 - counted, not fatal
            good[j] = False
            continue
        bb, ba, el = msg.b_before, msg.b_after, msg.eligibility
        rows[i] = (
            msg.index,
            msg.steps,
            msg.arrived,
            msg.arrival_time if msg.arrived else -1,
            msg.n_collisions,
            msg.min_clearance,
            msg.R,
            msg.R_time,
            msg.R_dist,
            (bb.goal, bb.smth, bb.clsn),
            (ba.goal, ba.smth, ba.clsn),
            (el.goal, el.smth, el.clsn),
            (bb.rep, bb.att),
            (ba.rep, ba.att),
            rows["file"][i],
        )
    return good


def rows_protobuf(datas: list[bytes], fid: int) -> tuple[np.ndarray, int]:
    """Rows of the messages ``datas`` through the protobuf class; ``(rows, undecodable count)``."""
    rows = _empty(len(datas), fid)
    good = _fill_protobuf(rows, datas, list(range(len(datas))))
    return rows[good], int((~good).sum())


def rows_fast(datas: list[bytes], fid: int) -> tuple[np.ndarray, int]:
    """:func:`rows_in` of the messages ``datas``."""
    ends = np.cumsum(np.fromiter(map(len, datas), np.int64, len(datas)))
    return rows_in(b"".join(datas), ends - np.diff(ends, prepend=0), ends, fid)


def rows_in(data: bytes, starts: np.ndarray, ends: np.ndarray, fid: int) -> tuple[np.ndarray, int]:
    """Rows of the messages ``data[starts[k]:ends[k]]``, in order: fixed-width heads (of any
    weight columns in ``schema.HEAD_TERMS``) in bulk, the others through protobuf;
    ``(rows, undecodable count)``."""
    m = len(starts)
    buf = np.frombuffer(data, np.uint8)
    lens = ends - starts
    rows = _empty(m, fid)
    todo = np.ones(m, bool)
    for terms, dt, mask, tags in _LAYOUTS:
        cand = np.flatnonzero(todo & (lens >= dt.itemsize))
        if not len(cand):
            continue
        raw = np.lib.stride_tricks.sliding_window_view(buf, dt.itemsize)[starts[cand]]  # one row copy each
        ok = (raw[:, mask] == tags).all(axis=1)
        sel = cand if ok.all() else cand[ok]
        if not len(sel):
            continue
        head = (raw if len(sel) == len(cand) else raw[ok]).view(dt).ravel()
        if len(sel) == m:
            sel = slice(None)
        todo[sel] = False
        for name in ("index", "steps", "n_collisions", "min_clearance", "R", "R_time", "R_dist"):
            rows[name][sel] = head[name]
        arrived = head["arrived"] != 0
        rows["arrived"][sel] = arrived
        rows["arrival_time"][sel] = np.where(arrived, head["arrival_time"], -1)
        for name in _TERMS:
            for k, term in enumerate(terms):
                if k < 3:
                    rows[name][sel, k] = head[f"{name}{k}"]
                elif name != "eligibility":  # a team's (b_rep, b_att)
                    rows[f"interaction_{name}"][sel, ("rep", "att").index(term)] = head[f"{name}{k}"]
    good = np.ones(m, bool)
    others = np.flatnonzero(todo)
    if len(others):
        datas = {int(i): data[starts[i] : ends[i]] for i in others}
        good[others] = _fill_protobuf(rows, datas, others.tolist())
    return (rows if good.all() else rows[good]), int((~good).sum())


def message_to_dict(m) -> dict:
    """A ``pathplan.Episode`` message as plain values (``EpisodeBatch.episode``'s shape)."""

    def terms(t) -> list[float]:
        return [t.goal, t.smth, t.clsn]

    team = {}
    if len(m.robots):  # a team's episode (docs/model.md section 13)
        names = [r.name for r in m.robots]
        team = {
            "robots": [
                {
                    "name": r.name,
                    "trajectory": [[x, y] for x, y in zip(r.x, r.y)],
                    "arrived": bool(r.arrived),
                    "arrival_time": int(r.arrival_time) if r.arrived else None,
                    "collision_steps": list(r.collision_steps),
                    "min_clearance": r.min_clearance,
                    "R": r.R,
                    "R_time": r.R_time,
                    "R_dist": r.R_dist,
                }
                for r in m.robots
            ],
            "collision_pairs": [{"robots": [names[c.a], names[c.b]], "step": c.step} for c in m.robot_collisions],
            "min_inter_robot_distance": m.min_robot_distance,
            "interaction_b_after": [m.b_after.rep, m.b_after.att],
        }
    return team | {
        "index": int(m.index),
        "trajectory": [[x, y] for x, y in zip(m.x, m.y)],
        "velocities": [[x, y] for x, y in zip(m.vx, m.vy)],
        "arrived": bool(m.arrived),
        "arrival_time": int(m.arrival_time) if m.arrived else None,
        "collision_steps": list(m.collision_steps),
        "min_clearance": m.min_clearance,
        "R": m.R,
        "R_time": m.R_time,
        "R_dist": m.R_dist,
        "b_before": terms(m.b_before),
        "b_after": terms(m.b_after),
        "eligibility": terms(m.eligibility),
    }
