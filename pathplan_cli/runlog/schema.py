"""The ``pathplan.Episode`` protobuf schema, built in Python (no ``protoc``), and a fast encoder.

One ``/episode`` message per learning episode (docs/log-schema.md lists every
field and its unit). The schema is declared here with ``descriptor_pb2`` and
turned into a message class with ``message_factory``; MCAP stores it as a
serialised ``FileDescriptorSet``, which is what Foxglove decodes.

Two encoders of the same messages:

* :func:`encode_reference` fills the generated message class field by field
  and calls ``SerializeToString`` (readable, slow: the definition);
* :func:`encode_batch` writes the protobuf wire format directly from the
  arrays of an :class:`~pathplan_cli.core.records.EpisodeBatch`: every scalar field
  uses a fixed-width wire type (``fixed64``, ``fixed32``, ``double``), so the
  scalar part of all rows is one NumPy structured array (:data:`HEAD`); only the
  variable-length arrays are joined per row.

Their bytes differ: ``encode_batch`` always writes the scalar fields, zeros
included, where ``SerializeToString`` leaves proto3 zero values out. Both are
valid encodings that decode to equal messages (tests check that, and that
re-serialising the decoded message gives the reference bytes).
"""

from __future__ import annotations

import json

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from pathplan_cli.core.records import EpisodeBatch, TeamBatch, pairs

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


def _outcome(batch: EpisodeBatch, i: int) -> tuple[EpisodeMessage, list[int]]:
    """A ``pathplan.Episode`` holding row ``i``'s outcome (index, steps, arrival, rewards,
    clearance, collision count), and the row's collision steps."""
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
    return m, cs


def encode_reference(batch: EpisodeBatch, i: int) -> bytes:
    """Row ``i`` of ``batch`` as a ``pathplan.Episode`` through the generated class."""
    n = int(batch.steps[i])
    m, cs = _outcome(batch, i)
    for name in ("b_before", "b_after", "eligibility"):
        t = getattr(m, name)
        t.goal, t.smth, t.clsn = (float(v) for v in getattr(batch, name)[i])
    m.x.extend(batch.positions[i, : n + 1, 0].tolist())
    m.y.extend(batch.positions[i, : n + 1, 1].tolist())
    m.vx.extend(batch.velocities[i, :n, 0].tolist())
    m.vy.extend(batch.velocities[i, :n, 1].tolist())
    m.collision_steps.extend(cs)
    return m.SerializeToString()


def encode_team(batch: TeamBatch, names: list[str], terms: list[str]) -> list[bytes]:
    """A team's ``batch.n`` rows through the generated class: the team's fields as for one robot
    (robot 0's path in ``x``, ``y``), the weights and eligibility with their ``rep``/``att``
    columns (``terms``: the objective's column names), every robot's path in ``robots``
    (``names``) and the collisions between them."""
    pair = pairs(batch.robots)
    out = []
    for i in range(batch.n):
        n = int(batch.steps[i])
        m, cs = _outcome(batch, i)
        for name in ("b_before", "b_after", "eligibility"):
            t = getattr(m, name)
            for term, v in zip(terms, getattr(batch, name)[i].tolist(), strict=True):
                setattr(t, term, v)
        m.collision_steps.extend(cs)
        s0 = int(batch.robot_steps[i, 0])
        m.x.extend(batch.robot_positions[i, 0, : s0 + 1, 0].tolist())
        m.y.extend(batch.robot_positions[i, 0, : s0 + 1, 1].tolist())
        m.vx.extend(batch.robot_velocities[i, 0, :s0, 0].tolist())
        m.vy.extend(batch.robot_velocities[i, 0, :s0, 1].tolist())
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
        for p, t in zip(*np.nonzero(batch.pair_collided[i, :, :n])):
            a, b = pair[p]
            m.robot_collisions.add(a=a, b=b, step=int(t) + 1)
        if np.isfinite(batch.min_robot_distance[i]):
            m.min_robot_distance = float(batch.min_robot_distance[i])
        out.append(m.SerializeToString())
    return out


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


_TERMS_LEN = 27  # three (1-byte tag + 8-byte double)
HEAD = np.dtype(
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
        + [x for k in range(3) for x in ((f"t_{name}{k}", "u1"), (f"{name}{k}", "<f8"))]
    ]
)
"""Fixed-width scalar part of one message (fields 1-12), 149 bytes."""

HEAD_TAGS = {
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
for _num, _name in ((10, "b_before"), (11, "b_after"), (12, "eligibility")):
    HEAD_TAGS[f"t_{_name}"] = _tag(_num, 2)
    HEAD_TAGS[f"l_{_name}"] = _TERMS_LEN
    HEAD_TAGS[f"t_{_name}0"] = _tag(1, 1)
    HEAD_TAGS[f"t_{_name}1"] = _tag(2, 1)
    HEAD_TAGS[f"t_{_name}2"] = _tag(3, 1)

_TAG_X, _TAG_Y, _TAG_VX, _TAG_VY, _TAG_CS = (_varint(_tag(k, 2)) for k in (13, 14, 15, 16, 17))
_LEN_CACHE: dict[int, bytes] = {}


def _len_bytes(n: int) -> bytes:
    b = _LEN_CACHE.get(n)
    if b is None:
        b = _LEN_CACHE[n] = _varint(n)
    return b


def encode_batch(batch: EpisodeBatch) -> list[bytes]:
    """The ``batch.n`` filled rows as ``pathplan.Episode`` wire bytes, one per episode.

    Decodes to the message :func:`encode_reference` builds; the bytes differ where
    a scalar is zero (written here, left out there).
    """
    n = batch.n
    head = np.zeros(n, HEAD)
    for k, v in HEAD_TAGS.items():
        head[k] = v
    steps = batch.steps[:n]
    collided = batch.collided[:n] & (np.arange(batch.max_steps) < steps[:, None])
    ncol = collided.sum(axis=1)
    head["index"] = batch.index[:n]
    head["steps"] = steps
    head["arrived"] = batch.arrived[:n]
    head["arrival_time"] = np.where(batch.arrived[:n], steps, -1)
    head["R"], head["R_time"], head["R_dist"] = batch.R[:n], batch.R_time[:n], batch.R_dist[:n]
    head["min_clearance"] = batch.min_clearance[:n]
    head["n_collisions"] = ncol
    for name in ("b_before", "b_after", "eligibility"):
        a = getattr(batch, name)[:n]
        for k in range(3):
            head[f"{name}{k}"] = a[:, k]
    hb = head.tobytes()
    H = HEAD.itemsize
    # contiguous per-coordinate rows, so each slice is one memcpy
    px = np.ascontiguousarray(batch.positions[:n, :, 0])
    py = np.ascontiguousarray(batch.positions[:n, :, 1])
    vx = np.ascontiguousarray(batch.velocities[:n, :, 0])
    vy = np.ascontiguousarray(batch.velocities[:n, :, 1])
    out = []
    steps_l = steps.tolist()
    ncol_l = ncol.tolist()
    join = b"".join
    for i in range(n):
        s = steps_l[i]
        lp = _len_bytes(8 * (s + 1))
        parts = [hb[i * H : (i + 1) * H], _TAG_X, lp, px[i, : s + 1].tobytes(), _TAG_Y, lp, py[i, : s + 1].tobytes()]
        if s:
            lv = _len_bytes(8 * s)
            parts += [_TAG_VX, lv, vx[i, :s].tobytes(), _TAG_VY, lv, vy[i, :s].tobytes()]
        if ncol_l[i]:
            cs = join(_varint(t) for t in (np.flatnonzero(collided[i, :s]) + 1).tolist())
            parts += [_TAG_CS, _len_bytes(len(cs)), cs]
        out.append(join(parts))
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
