"""The ``pathplan.Episode`` protobuf schema, built in Python (no ``protoc``), and a fast encoder.

One ``/episode`` message per learning episode (docs/log-schema.md lists every
field and its unit). The schema is declared here with ``descriptor_pb2`` and
turned into a message class with ``message_factory``; MCAP stores it as a
serialised ``FileDescriptorSet``, which is what Foxglove decodes.

Two encoders of the same messages:

* :func:`encode_reference` fills the generated message class field by field
  and calls ``SerializeToString`` (readable, slow: the definition);
* :func:`encode_batch` writes the protobuf wire format directly from the
  arrays of an :class:`~pathplan_cli.core.records.EpisodeBatch` of any number of
  robots (a team's robots, collisions and interaction weights included): every
  scalar field uses a fixed-width wire type (``fixed64``, ``fixed32``, ``double``),
  so the scalar part of all rows is one NumPy structured array (:func:`head_dtype`,
  a robot's scalars :data:`ROBOT_TAIL`); only the variable-length arrays are joined per row.

Their bytes differ: ``encode_batch`` always writes the scalar fields, zeros
included, where ``SerializeToString`` leaves proto3 zero values out. Both are
valid encodings that decode to equal messages (tests check that, and that
re-serialising the decoded message gives the reference bytes).
"""

from __future__ import annotations

import json

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from pathplan_cli.core.records import EpisodeBatch, pairs

PACKAGE = "pathplan"
EPISODE = "pathplan.Episode"
"""Schema name of the ``/episode`` channel."""
FILE_NAME = "pathplan/episode.proto"

_F = descriptor_pb2.FieldDescriptorProto

# (name, number, type, label, type_name, doc) - the order is the wire order of encode_batch.
TERMS_FIELDS = (
    ("goal", 1, _F.TYPE_DOUBLE, "b1 / E_goal (Eq. 2)"),
    ("smth", 2, _F.TYPE_DOUBLE, "b2 / E_smth (Eq. 4)"),
    ("clsn", 3, _F.TYPE_DOUBLE, "b3 / E_clsn (Eq. 5)"),
    ("rep", 4, _F.TYPE_DOUBLE, "b_rep / E_rep (a team's repulsion, docs/model.md section 13)"),
    ("att", 5, _F.TYPE_DOUBLE, "b_att / E_att (a team's attraction)"),
)
# A team's episode (docs/log-schema.md): every robot's path, and the robot-robot collisions.
ROBOT_FIELDS = (
    ("name", 1, _F.TYPE_STRING, None),
    ("x", 2, -_F.TYPE_DOUBLE, None),
    ("y", 3, -_F.TYPE_DOUBLE, None),
    ("arrived", 4, _F.TYPE_BOOL, None),
    ("arrival_time", 5, _F.TYPE_SFIXED32, None),
    ("collision_steps", 6, -_F.TYPE_UINT32, None),
    ("min_clearance", 7, _F.TYPE_DOUBLE, None),
    ("R", 8, _F.TYPE_DOUBLE, None),
    ("R_time", 9, _F.TYPE_DOUBLE, None),
    ("R_dist", 10, _F.TYPE_DOUBLE, None),
)
ROBOT_COLLISION_FIELDS = (
    ("a", 1, _F.TYPE_UINT32, None),
    ("b", 2, _F.TYPE_UINT32, None),
    ("step", 3, _F.TYPE_UINT32, None),
)
EPISODE_FIELDS = (
    ("index", 1, _F.TYPE_FIXED64, None),
    ("steps", 2, _F.TYPE_FIXED32, None),
    ("arrived", 3, _F.TYPE_BOOL, None),
    ("arrival_time", 4, _F.TYPE_SFIXED32, None),
    ("R", 5, _F.TYPE_DOUBLE, None),
    ("R_time", 6, _F.TYPE_DOUBLE, None),
    ("R_dist", 7, _F.TYPE_DOUBLE, None),
    ("min_clearance", 8, _F.TYPE_DOUBLE, None),
    ("n_collisions", 9, _F.TYPE_FIXED32, None),
    ("b_before", 10, _F.TYPE_MESSAGE, ".pathplan.Terms"),
    ("b_after", 11, _F.TYPE_MESSAGE, ".pathplan.Terms"),
    ("eligibility", 12, _F.TYPE_MESSAGE, ".pathplan.Terms"),
    ("x", 13, -_F.TYPE_DOUBLE, None),  # negative type: repeated (packed)
    ("y", 14, -_F.TYPE_DOUBLE, None),
    ("vx", 15, -_F.TYPE_DOUBLE, None),
    ("vy", 16, -_F.TYPE_DOUBLE, None),
    ("collision_steps", 17, -_F.TYPE_UINT32, None),
    ("robots", 18, -_F.TYPE_MESSAGE, ".pathplan.Episode.Robot"),  # a team's; absent for one robot
    ("robot_collisions", 19, -_F.TYPE_MESSAGE, ".pathplan.Episode.RobotCollision"),
    ("min_robot_distance", 20, _F.TYPE_DOUBLE, None),
)


def file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    """``pathplan/episode.proto`` (proto3): messages ``Terms`` and ``Episode`` (with a team's
    nested ``Episode.Robot`` and ``Episode.RobotCollision``)."""
    fd = descriptor_pb2.FileDescriptorProto(name=FILE_NAME, package=PACKAGE, syntax="proto3")
    terms = fd.message_type.add(name="Terms")
    for name, num, typ, _doc in TERMS_FIELDS:
        terms.field.add(name=name, number=num, type=typ, label=_F.LABEL_OPTIONAL, json_name=name)
    ep = fd.message_type.add(name="Episode")
    for msg_name, spec in (("Robot", ROBOT_FIELDS), ("RobotCollision", ROBOT_COLLISION_FIELDS)):
        msg = ep.nested_type.add(name=msg_name)  # Episode.Robot, Episode.RobotCollision
        for name, num, typ, _ in spec:
            f = msg.field.add(name=name, number=num, type=abs(typ), json_name=name)
            f.label = _F.LABEL_REPEATED if typ < 0 else _F.LABEL_OPTIONAL
    for name, num, typ, type_name in EPISODE_FIELDS:
        f = ep.field.add(name=name, number=num, type=abs(typ), json_name=name)
        f.label = _F.LABEL_REPEATED if typ < 0 else _F.LABEL_OPTIONAL
        if type_name:
            f.type_name = type_name
    return fd


def file_descriptor_set() -> bytes:
    """The MCAP schema data of ``/episode``: a serialised ``FileDescriptorSet``."""
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.append(file_descriptor())
    return fds.SerializeToString()


def _build_class():
    pool = descriptor_pool.DescriptorPool()  # private pool: no clash with other protobuf users
    pool.Add(file_descriptor())
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(EPISODE))


EpisodeMessage = _build_class()
"""Generated message class of ``pathplan.Episode`` (for reading, and the reference encoder)."""


TERMS = ("goal", "smth", "clsn")
"""The weight columns of one robot without interaction terms (a team adds ``rep``, ``att``)."""
TERM_NUMBER = {name: num for name, num, _t, _d in TERMS_FIELDS}


def encode_reference(batch: EpisodeBatch, i: int, terms=TERMS, names=None) -> bytes:
    """Row ``i`` of ``batch`` as a ``pathplan.Episode`` through the generated class (the definition
    :func:`encode_batch` is tested against). ``terms``: the weight columns' names; ``names``: a
    team's robot names (every robot's path in ``robots``), None for a robot alone."""
    n = int(batch.steps[i])
    m = EpisodeMessage()
    m.index = int(batch.index[i])
    m.steps = n
    m.arrived = bool(batch.arrived[i])
    m.arrival_time = n if batch.arrived[i] else -1
    m.R, m.R_time, m.R_dist = float(batch.R[i]), float(batch.R_time[i]), float(batch.R_dist[i])
    m.min_clearance = float(batch.min_clearance[i])
    cs = batch.collision_steps(i)
    m.n_collisions = len(cs)
    for name in ("b_before", "b_after", "eligibility"):
        t = getattr(m, name)
        for term, v in zip(terms, getattr(batch, name)[i].tolist(), strict=True):
            setattr(t, term, v)
    m.collision_steps.extend(cs)
    s0 = int(batch.robot_steps[i, 0])  # x, y, vx, vy: robot 0's path
    m.x.extend(batch.robot_positions[i, 0, : s0 + 1, 0].tolist())
    m.y.extend(batch.robot_positions[i, 0, : s0 + 1, 1].tolist())
    m.vx.extend(batch.robot_velocities[i, 0, :s0, 0].tolist())
    m.vy.extend(batch.robot_velocities[i, 0, :s0, 1].tolist())
    if names is not None:
        for r in range(batch.robots):
            k = int(batch.robot_steps[i, r])
            rob = m.robots.add(name=names[r])
            rob.x.extend(batch.robot_positions[i, r, : k + 1, 0].tolist())
            rob.y.extend(batch.robot_positions[i, r, : k + 1, 1].tolist())
            rob.arrived = bool(batch.robot_arrived[i, r])
            rob.arrival_time = k if batch.robot_arrived[i, r] else -1
            rob.collision_steps.extend((np.flatnonzero(batch.robot_collided[i, r, :k]) + 1).tolist())
            rob.min_clearance = float(batch.robot_min_clearance[i, r])
            rob.R, rob.R_time, rob.R_dist = (float(batch.robot_R[i, r]), float(batch.robot_R_time[i, r]),
                                             float(batch.robot_R_dist[i, r]))  # fmt: skip
        pair = pairs(batch.robots)
        for p, t in zip(*np.nonzero(batch.pair_collided[i, :, :n])):
            a, b = pair[p]
            m.robot_collisions.add(a=a, b=b, step=int(t) + 1)
        if np.isfinite(batch.min_robot_distance[i]):
            m.min_robot_distance = float(batch.min_robot_distance[i])
    return m.SerializeToString()


# ------------------------------------------------------------------- fast encoder
def _tag(number: int, wire: int) -> int:
    return (number << 3) | wire


def _varint(v: int) -> bytes:
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def head_dtype(terms: int = 3) -> np.dtype:
    """Fixed-width part of one message (fields 1-12) with ``terms`` doubles in each ``Terms``:
    149 bytes for 3 (a robot alone), 176 for 4, 203 for 5."""
    return np.dtype(
        [
            ("t_index", "u1"),
            ("index", "<u8"),
            ("t_steps", "u1"),
            ("steps", "<u4"),
            ("t_arrived", "u1"),
            ("arrived", "u1"),
            ("t_arrival", "u1"),
            ("arrival_time", "<i4"),
            ("t_R", "u1"),
            ("R", "<f8"),
            ("t_R_time", "u1"),
            ("R_time", "<f8"),
            ("t_R_dist", "u1"),
            ("R_dist", "<f8"),
            ("t_clear", "u1"),
            ("min_clearance", "<f8"),
            ("t_ncol", "u1"),
            ("n_collisions", "<u4"),
        ]
        + [
            item
            for name in ("b_before", "b_after", "eligibility")
            for item in [(f"t_{name}", "u1"), (f"l_{name}", "u1")]
            + [x for k in range(terms) for x in ((f"t_{name}{k}", "u1"), (f"{name}{k}", "<f8"))]
        ]
    )


def head_tags(terms=TERMS) -> dict[str, int]:
    """The tag and length bytes of :func:`head_dtype` for the weight columns ``terms``."""
    tags = {
        "t_index": _tag(1, 1),
        "t_steps": _tag(2, 5),
        "t_arrived": _tag(3, 0),
        "t_arrival": _tag(4, 5),
        "t_R": _tag(5, 1),
        "t_R_time": _tag(6, 1),
        "t_R_dist": _tag(7, 1),
        "t_clear": _tag(8, 1),
        "t_ncol": _tag(9, 5),
    }
    for num, name in ((10, "b_before"), (11, "b_after"), (12, "eligibility")):
        tags[f"t_{name}"] = _tag(num, 2)
        tags[f"l_{name}"] = 9 * len(terms)
        for k, term in enumerate(terms):
            tags[f"t_{name}{k}"] = _tag(TERM_NUMBER[term], 1)
    return tags


HEAD = head_dtype(3)
"""The head of a robot alone's message, 149 bytes."""
HEAD_TAGS = head_tags(TERMS)
HEAD_TERMS = (TERMS, (*TERMS, "rep"), (*TERMS, "att"), (*TERMS, "rep", "att"))
"""The weight columns a head can have (a team's interaction terms: repulsion, attraction, both)."""

_TAG_X, _TAG_Y, _TAG_VX, _TAG_VY, _TAG_CS, _TAG_ROBOT, _TAG_PAIR = (
    _varint(_tag(k, 2)) for k in (13, 14, 15, 16, 17, 18, 19)
)
_TAG_MIN_DIST = _varint(_tag(20, 1))
_R_TAG_X, _R_TAG_Y, _R_TAG_CS = (_varint(_tag(k, 2)) for k in (2, 3, 6))
ROBOT_TAIL = np.dtype(
    [("t_arrived", "u1"), ("arrived", "u1"), ("t_arrival", "u1"), ("arrival_time", "<i4")]
    + [x for name in ("min_clearance", "R", "R_time", "R_dist") for x in ((f"t_{name}", "u1"), (name, "<f8"))]
)
"""Fixed-width end of an ``Episode.Robot`` (fields 4, 5, 7-10), 43 bytes."""
_ROBOT_TAIL_TAGS = {"t_arrived": _tag(4, 0), "t_arrival": _tag(5, 5), "t_min_clearance": _tag(7, 1),
                    "t_R": _tag(8, 1), "t_R_time": _tag(9, 1), "t_R_dist": _tag(10, 1)}  # fmt: skip
_LENS: list[bytes] = []


def _lengths(n: int) -> list[bytes]:
    """Varints of ``0 .. n`` (at least), by index: a list lookup is the cheapest per row."""
    if len(_LENS) <= n:
        _LENS.extend(_varint(k) for k in range(len(_LENS), 2 * n + 64))
    return _LENS


def _len_bytes(n: int) -> bytes:
    return _lengths(n)[n]


def _bytes(a: np.ndarray) -> bytes:
    """The bytes of ``a`` in C order (slicing bytes costs less than slicing a memoryview of them)."""
    return np.ascontiguousarray(a).tobytes()


def _coordinates(pos: np.ndarray, vel: np.ndarray, steps: int):
    """x, y of ``pos`` (n, S+1, 2) and vx, vy of ``vel`` (n, S, 2), up to ``steps`` steps, as bytes
    of contiguous rows, and the row widths [bytes]."""
    out = [_bytes(a[:, :w, k]) for a, w in ((pos, steps + 1), (vel, steps)) for k in (0, 1)]
    return (*out, 8 * (steps + 1), 8 * steps)


def _steps_varints(collided: np.ndarray, steps: np.ndarray) -> tuple[bytes, list[int], np.ndarray]:
    """The packed varints of every row's collision times ``t`` (1-based, ``t <= steps``): one
    string for all rows, each row's end in it, and each row's count."""
    hit = collided & (np.arange(collided.shape[1]) < steps[:, None])
    rows, t = np.nonzero(hit)
    t = (t + 1).astype(np.uint64)
    width = 1 + (t >= 1 << 7) + (t >= 1 << 14) + (t >= 1 << 21)
    groups = np.stack([(t >> (7 * k)) & 0x7F for k in range(4)], axis=1).astype(np.uint8)
    groups[:, :3] |= np.uint8(0x80) * (np.arange(1, 4) < width[:, None])
    data = groups[np.arange(4) < width[:, None]].tobytes()
    ends = np.cumsum(np.bincount(rows, weights=width, minlength=len(steps))).astype(np.int64)
    return data, ends.tolist(), np.bincount(rows, minlength=len(steps))


def encode_batch(batch: EpisodeBatch, terms=TERMS, names=None) -> list[bytes]:
    """The ``batch.n`` filled rows as ``pathplan.Episode`` wire bytes, one per episode.

    ``terms``: the names of the weight columns (``batch.b_after.shape[1]`` of them); ``names``: a
    team's robot names, every robot's path then written in ``robots``, or None (a robot alone).
    Decodes to the message :func:`encode_reference` builds; the bytes differ where a scalar is zero
    (written here, left out there) and in the order of a robot's fields (its scalars last).
    """
    n = batch.n
    dt = head_dtype(len(terms))
    head = np.zeros(n, dt)
    for k, v in head_tags(terms).items():
        head[k] = v
    steps = batch.steps[:n]
    cs_data, cs_ends, ncol = _steps_varints(batch.collided[:n], steps)
    head["index"] = batch.index[:n]
    head["steps"] = steps
    head["arrived"] = batch.arrived[:n]
    head["arrival_time"] = np.where(batch.arrived[:n], steps, -1)
    head["R"], head["R_time"], head["R_dist"] = batch.R[:n], batch.R_time[:n], batch.R_dist[:n]
    head["min_clearance"] = batch.min_clearance[:n]
    head["n_collisions"] = ncol
    for name in ("b_before", "b_after", "eligibility"):
        a = getattr(batch, name)[:n]
        for k in range(len(terms)):
            head[f"{name}{k}"] = a[:, k]
    hb, H = _bytes(head), dt.itemsize
    s0 = batch.robot_steps[:n, 0]
    top = int(s0.max(initial=0))
    px, py, vx, vy, wp, wv = _coordinates(batch.robot_positions[:n, 0], batch.robot_velocities[:n, 0], top)
    L, join = _lengths(max(8 * (top + 1), int(cs_ends[-1]) if n else 0)), b"".join
    xw, vw = (8 * (s0 + 1)).tolist(), (8 * s0).tolist()
    heads = [hb[a : a + H] for a in range(0, n * H, H)]  # every piece by a list comprehension: ~1 us a row
    xs = [px[a : a + w] for a, w in zip(range(0, n * wp, wp), xw)]
    ys = [py[a : a + w] for a, w in zip(range(0, n * wp, wp), xw)]
    vxs = [vx[a : a + w] for a, w in zip(range(0, n * wv, wv), vw)]
    vys = [vy[a : a + w] for a, w in zip(range(0, n * wv, wv), vw)]
    lps, lvs = [L[w] for w in xw], [L[w] for w in vw]
    tails = [b""] * n  # collision times, then a team's robots
    for i in np.flatnonzero(ncol).tolist():
        c0 = cs_ends[i - 1] if i else 0
        tails[i] = join((_TAG_CS, L[cs_ends[i] - c0], cs_data[c0 : cs_ends[i]]))
    if names is not None:
        tails = [t + join(p) for t, p in zip(tails, _robot_parts(batch, names))]
    TX, TY, TVX, TVY = _TAG_X, _TAG_Y, _TAG_VX, _TAG_VY
    out = [
        join((h, TX, lp, x, TY, lp, y, TVX, lv, u, TVY, lv, v, t))
        for h, lp, x, y, lv, u, v, t in zip(heads, lps, xs, ys, lvs, vxs, vys, tails)
    ]
    for i in np.flatnonzero(s0 == 0).tolist():  # no step: no velocities at all
        out[i] = join((heads[i], TX, lps[i], xs[i], TY, lps[i], ys[i], tails[i]))
    return out


def _robot_parts(batch: EpisodeBatch, names) -> list[list[bytes]]:
    """Per row: the wire parts of every robot (field 18), the robot-robot collisions (19) and the
    closest approach (20, when finite)."""
    n, R = batch.n, batch.robots
    steps = batch.robot_steps[:n]
    tail = np.zeros((n, R), ROBOT_TAIL)
    for k, v in _ROBOT_TAIL_TAGS.items():
        tail[k] = v
    tail["arrived"] = batch.robot_arrived[:n]
    tail["arrival_time"] = np.where(batch.robot_arrived[:n], steps, -1)
    tail["min_clearance"] = batch.robot_min_clearance[:n]
    tail["R"], tail["R_time"], tail["R_dist"] = batch.robot_R[:n], batch.robot_R_time[:n], batch.robot_R_dist[:n]
    tb, T = _bytes(tail), ROBOT_TAIL.itemsize
    S1 = int(steps.max(initial=0)) + 1
    px, py = _bytes(batch.robot_positions[:n, :, :S1, 0]), _bytes(batch.robot_positions[:n, :, :S1, 1])
    cs_data, cs_ends, _ = _steps_varints(batch.robot_collided[:n].reshape(n * R, -1), steps.reshape(-1))
    name_parts = [b"\x0a" + _len_bytes(len(nm.encode())) + nm.encode() for nm in names]
    pair = pairs(R)
    within = np.arange(batch.max_steps) < batch.steps[:n, None, None]
    pair_rows, pair_p, pair_t = np.nonzero(batch.pair_collided[:n] & within)
    pair_msgs = [
        b"".join((_TAG_PAIR, _len_bytes(len(sub)), sub))
        for sub in (
            b"".join((b"\x08", _varint(pair[p][0]), b"\x10", _varint(pair[p][1]), b"\x18", _varint(t + 1)))
            for p, t in zip(pair_p.tolist(), pair_t.tolist())
        )
    ]
    pair_ends = np.cumsum(np.bincount(pair_rows, minlength=n)).tolist()
    dist = batch.min_robot_distance[:n]
    dist_bytes = np.asarray(dist, "<f8").tobytes()
    finite = np.isfinite(dist).tolist()
    L, join = _len_bytes, b"".join
    out = []
    c0 = p0 = 0
    for i in range(n):
        parts = []
        for r in range(R):
            j = i * R + r
            k = int(steps[i, r])
            a, b = j * 8 * S1, j * 8 * S1 + 8 * (k + 1)
            lp = L(8 * (k + 1))
            sub = [name_parts[r], _R_TAG_X, lp, px[a:b], _R_TAG_Y, lp, py[a:b]]
            c1 = cs_ends[j]
            if c1 > c0:
                sub += [_R_TAG_CS, L(c1 - c0), cs_data[c0:c1]]
                c0 = c1
            sub.append(tb[j * T : (j + 1) * T])
            body = join(sub)
            parts += [_TAG_ROBOT, L(len(body)), body]
        p1 = pair_ends[i]
        parts += pair_msgs[p0:p1]
        p0 = p1
        if finite[i]:
            parts += [_TAG_MIN_DIST, dist_bytes[8 * i : 8 * i + 8]]
        out.append(parts)
    return out


# ------------------------------------------------------------------ JSON schemas
CONFIG = "pathplan.Config"
CONFIG_SCHEMA = json.dumps(
    {
        "title": CONFIG,
        "description": "The resolved world and experiment of a run (written once per log file).",
        "type": "object",
        "properties": {
            "format": {"type": "string", "description": "log format id, 'pathplan-log/1'"},
            "pathplan_version": {"type": "string"},
            "world": {"type": "object", "description": "pathplan World, every default written out"},
            "experiment": {"type": "object", "description": "pathplan Experiment, every default written out"},
            "first_episode": {"type": "integer", "description": "episode index this file starts at"},
            "wall_time": {"type": "number", "description": "UNIX time [s] when this file was opened"},
        },
    }
).encode()

PROGRESS = "pathplan.Progress"
PROGRESS_SCHEMA = json.dumps(
    {
        "title": PROGRESS,
        "description": "Written at every flush: how far the run got, and when.",
        "type": "object",
        "properties": {
            "episodes": {"type": "integer", "description": "episodes done (last index + 1)"},
            "wall_time": {"type": "number", "description": "UNIX time [s] of the flush"},
            "b": {
                "type": "array",
                "items": {"type": "number"},
                "description": "weights (b1, b2, b3) after the last episode",
            },
        },
    }
).encode()

assert HEAD.itemsize == 149, HEAD.itemsize
