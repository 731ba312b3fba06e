"""The ``/field`` and ``/field_scene`` channels of a weight-field run (docs/log-schema.md).

``/field`` (protobuf ``pathplan.WeightField``): the layout of the weight field
and every cell's weights, every ``FIELD_EVERY`` episodes and at the end of a
session; ``/field_scene`` (``foxglove.SceneUpdate``): the same field as
coloured cells under the paths, so it shows in Foxglove's 3D panel. A global
run writes neither. :func:`read_fields` reads them back.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.KeyValuePair_pb2 import KeyValuePair
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog.files import log_files
from pathplan_cli.runlog.scenes import FRAME, _color, _pose

FIELD_EVERY = 10_000
"""Episodes between two ``/field`` messages (and one after a session's last episode)."""
TOPIC_FIELD, TOPIC_FIELD_SCENE = "/field", "/field_scene"
SCHEMA = "pathplan.WeightField"

_F = descriptor_pb2.FieldDescriptorProto
FIELDS = (
    ("episode", 1, _F.TYPE_FIXED64),  # episodes done when the field was taken
    ("nx", 2, _F.TYPE_UINT32),  # cells along x
    ("ny", 3, _F.TYPE_UINT32),  # cells along y
    ("width", 4, _F.TYPE_DOUBLE),  # arena W, H [world units]: cell (ix, iy) is
    ("height", 5, _F.TYPE_DOUBLE),  # [ix W/nx, (ix+1) W/nx) x [iy H/ny, (iy+1) H/ny)
    ("b1", 6, -_F.TYPE_DOUBLE),  # per cell c = ix * ny + iy
    ("b2", 7, -_F.TYPE_DOUBLE),
    ("b3", 8, -_F.TYPE_DOUBLE),
    ("b_rep", 9, -_F.TYPE_DOUBLE),  # a team's interaction weights, where the experiment has them
    ("b_att", 10, -_F.TYPE_DOUBLE),
)
COLUMNS = {"goal": "b1", "smth": "b2", "clsn": "b3", "rep": "b_rep", "att": "b_att"}
"""The message's field of each term of the objective (``TeamScene.term_names``)."""


def file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    fd = descriptor_pb2.FileDescriptorProto(name="pathplan/weight_field.proto", package="pathplan", syntax="proto3")
    m = fd.message_type.add(name="WeightField")
    for name, num, typ in FIELDS:
        f = m.field.add(name=name, number=num, type=abs(typ), json_name=name)
        f.label = _F.LABEL_REPEATED if typ < 0 else _F.LABEL_OPTIONAL
    return fd


def file_descriptor_set() -> bytes:
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.append(file_descriptor())
    return fds.SerializeToString()


def _build_class():
    pool = descriptor_pool.DescriptorPool()
    pool.Add(file_descriptor())
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(SCHEMA))


FieldMessage = _build_class()


def encode(
    episode: int, b: np.ndarray, cells: tuple[int, int], W: float, H: float, terms=("goal", "smth", "clsn")
) -> bytes:
    """One ``pathplan.WeightField``; ``b`` (nx * ny, n) with a column per term of ``terms``."""
    b = np.asarray(b, dtype=float).reshape(-1, len(terms))
    m = FieldMessage(episode=int(episode), nx=int(cells[0]), ny=int(cells[1]), width=float(W), height=float(H))
    for k, term in enumerate(terms):
        getattr(m, COLUMNS[term]).extend(b[:, k].tolist())
    return m.SerializeToString()


def scene(b: np.ndarray, cells: tuple[int, int], W: float, H: float, initial, timestamp_ns: int) -> SceneUpdate:
    """``/field_scene``: one flat cube per cell under the paths (z < 0), coloured by ``b3`` against
    its initial value (blue lower, grey equal, red higher; full colour at a change of 100 %)."""
    nx, ny = cells
    b = np.asarray(b, dtype=float).reshape(nx * ny, -1)
    b30 = float(initial[2]) if abs(float(initial[2])) > 1e-12 else 1.0
    up = SceneUpdate()
    e = up.entities.add(id="weight_field", frame_id=FRAME)
    e.timestamp.FromNanoseconds(timestamp_ns)
    e.metadata.append(KeyValuePair(key="cells", value=f"{nx}x{ny}"))
    e.metadata.append(KeyValuePair(key="colour", value="b3 / b3(initial): blue < 1 < red"))
    dx, dy = W / nx, H / ny
    for c in range(nx * ny):
        ix, iy = divmod(c, ny)
        s = float(np.clip(b[c, 2] / b30 - 1.0, -1.0, 1.0))
        col = (0.6 + 0.4 * s, 0.6 - 0.4 * abs(s), 0.6 - 0.4 * s, 0.45)
        e.cubes.add(
            pose=_pose((ix + 0.5) * dx, (iy + 0.5) * dy, -0.2),
            size=Vector3(x=dx * 0.98, y=dy * 0.98, z=0.1),
            color=_color(*col),
        )
    return up


@dataclass
class FieldHistory:
    """The ``/field`` messages of a run: ``episodes`` (n,), ``b`` (n, nx * ny, 3 + m), the layout."""

    episodes: np.ndarray
    b: np.ndarray
    cells: tuple[int, int]
    width: float
    height: float

    def grid(self, i: int = -1) -> np.ndarray:
        """Message ``i``'s weights as ``[ix][iy][k]``."""
        return self.b[i].reshape(self.cells[0], self.cells[1], -1)


def read_fields(run_dir: str | Path) -> FieldHistory | None:
    """Every ``/field`` message of the run's log files, in episode order (the later copy of a repeat
    kept); ``None`` for a run without a weight field."""
    from mcap.reader import make_reader

    got: dict[int, np.ndarray] = {}
    layout = None
    for path in log_files(run_dir):
        try:
            with open(path, "rb") as fh:
                for _s, _c, msg in make_reader(fh).iter_messages(topics=[TOPIC_FIELD]):
                    m = FieldMessage.FromString(msg.data)
                    layout = ((int(m.nx), int(m.ny)), float(m.width), float(m.height))
                    cols = [m.b1, m.b2, m.b3] + [c for c in (m.b_rep, m.b_att) if len(c)]
                    got[int(m.episode)] = np.stack(cols, axis=1)
        except Exception as err:  # a damaged or truncated file: keep what was read
            if not got:
                raise PathplanError(f"{path}: cannot read the /field channel ({err})") from None
    if layout is None:
        return None
    eps = sorted(got)
    return FieldHistory(np.array(eps, dtype=np.int64), np.stack([got[k] for k in eps]), *layout)
