"""The bulk decode of ``/episode`` scalars equals protobuf decoding, message by message."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader
from test_log import synthetic_batch, write_synthetic

from pathplan_cli.runlog import log_files, read_log, schema
from pathplan_cli.runlog.decode import SCALARS, rows_fast, rows_protobuf


def test_fast_decode_equals_protobuf_decode(tmp_path):
    write_synthetic(tmp_path, [synthetic_batch(300, 0), synthetic_batch(50, 300)])
    with open(log_files(tmp_path)[0], "rb") as fh:
        datas = [m.data for _s, _c, m in make_reader(fh).iter_messages(topics=["/episode"])]
    assert len(datas) == 350
    fast, bad_fast = rows_fast(datas, 3)
    slow, bad_slow = rows_protobuf(datas, 3)
    assert bad_fast == bad_slow == 0
    for name in SCALARS.names:
        assert np.array_equal(fast[name], slow[name]), name
    log = read_log(tmp_path)
    assert np.array_equal(log.R, slow["R"]) and np.array_equal(log.b_after, slow["b_after"])


def test_foreign_and_undecodable_messages_keep_their_order():
    b = synthetic_batch(4, 0)
    ours = schema.encode_batch(b)
    foreign = schema.encode_reference(b, 1)  # another protobuf writer: no fixed-width head
    assert foreign != ours[1]
    datas = [ours[0], foreign, b"\xff\xff\xff", ours[3]]
    rows, bad = rows_fast(datas, 0)
    assert bad == 1
    assert rows["index"].tolist() == [0, 1, 3] and rows["R"].tolist() == [b.R[0], b.R[1], b.R[3]]
    assert rows["arrival_time"].tolist() == [b.steps[k] if b.arrived[k] else -1 for k in (0, 1, 3)]
