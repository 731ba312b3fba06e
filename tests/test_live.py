"""``pathplan learn --live``: a real WebSocket client against a real run, no mock.

The server (foxglove-sdk 0.30) speaks subprotocol ``foxglove.sdk.v1``: it sends
``serverInfo`` and ``advertise`` as JSON text; the client sends ``subscribe``;
each message arrives as a binary frame: opcode 0x01, subscription id (u32 LE),
log time (u64 LE), payload.
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import websockets
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from runs_helpers import SMALL, invoke, refused

from pathplan_cli import config
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.runlog import live
from pathplan_cli.runlog.scenes import world_scene

SUBPROTOCOL = "foxglove.sdk.v1"
REPO = Path(__file__).resolve().parent.parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_learn(port: int, out: Path, *args) -> subprocess.Popen:
    """``pathplan learn --live`` in a process of its own (the client runs in this one)."""
    cmd = [sys.executable, "-m", "pathplan_cli", "learn", "-q", "--no-plots", "--out", str(out)]
    cmd += ["--live", "--port", str(port), *map(str, args)]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


async def connect(port: int, timeout: float = 120.0):
    """Connect as soon as the server listens (the process imports and probes first)."""
    end = time.monotonic() + timeout
    while True:
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None)
        except OSError:
            if time.monotonic() > end:
                raise
            await asyncio.sleep(0.05)


def decode(frame: bytes) -> tuple[int, int, bytes]:
    """A binary message frame: (subscription id, log time [ns], payload)."""
    assert frame[0] == 0x01, frame[:1]
    sub, t = struct.unpack_from("<IQ", frame, 1)
    return sub, t, frame[13:]


async def subscribe(ws, topics: list[str]) -> dict[int, dict]:
    """Read serverInfo and the advertisements; subscribe to ``topics``. Returns {subscription id: channel}."""
    info = json.loads(await ws.recv())
    assert info["op"] == "serverInfo", info
    channels: dict[str, dict] = {}
    while not set(topics) <= set(channels):
        msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
        if msg["op"] == "advertise":
            channels.update({c["topic"]: c for c in msg["channels"]})
    subs = {i: channels[t] for i, t in enumerate(topics, start=1)}
    req = [{"id": i, "channelId": c["id"]} for i, c in subs.items()]
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": req}))
    return subs


def stalled_client(port: int, channel_ids: list[int]) -> socket.socket:
    """A raw WebSocket client with a tiny receive buffer that subscribes and then never reads."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(
        (
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n"
        ).encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)  # byte by byte: nothing past the handshake is read
    assert b" 101 " in head.split(b"\r\n")[0], head
    body = json.dumps(
        {"op": "subscribe", "subscriptions": [{"id": i + 1, "channelId": c} for i, c in enumerate(channel_ids)]}
    ).encode()
    mask = os.urandom(4)
    assert len(body) < 1 << 16
    length = bytes([0x80 | len(body)]) if len(body) < 126 else bytes([0x80 | 126]) + struct.pack(">H", len(body))
    s.sendall(b"\x81" + length + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(body)))
    return s


TOPICS = [live.TOPIC_WORLD, live.TOPIC_PATH, live.TOPIC_PROGRESS, live.TOPIC_SCALARS]
N = 30_000


async def _watch(port: int, proc) -> tuple[dict, dict[str, list], float, bytes | None]:
    """Subscribe to every channel until the run ends; a second client joins late for /world only."""
    ws = await connect(port)
    subs = await subscribe(ws, TOPICS)
    got: dict[str, list] = {t: [] for t in TOPICS}
    late_world = None
    t0 = time.monotonic()
    try:
        while True:
            frame = await asyncio.wait_for(ws.recv(), 60)
            if isinstance(frame, str):
                continue
            sub, t_ns, payload = decode(frame)
            got[subs[sub]["topic"]].append((t_ns, payload))
            if late_world is None and len(got[live.TOPIC_PROGRESS]) == 3:
                late = await connect(port)
                await subscribe(late, [live.TOPIC_WORLD])
                # Within a second: the subscription itself brings the world (it is re-sent only every 2 s).
                late_world = decode(await asyncio.wait_for(late.recv(), 1.0))[2]
                await late.close()
    except websockets.ConnectionClosed:  # the run ended: the server stopped
        proc.wait(60)
    return subs, got, time.monotonic() - t0, late_world


@pytest.fixture(scope="module")
def watched(tmp_path_factory):
    out = tmp_path_factory.mktemp("live") / "run"
    port = free_port()
    proc = start_learn(port, out, "worlds/fig1.yaml", "-n", N)
    subs, got, seconds, late_world = asyncio.run(_watch(port, proc))
    stdout, stderr = proc.communicate(timeout=60)
    print({t: len(v) for t, v in got.items()}, f"{seconds:.1f} s")
    assert proc.returncode == 0, stderr
    return {
        "subs": subs,
        "got": got,
        "seconds": seconds,
        "late": late_world,
        "out": out,
        "stderr": stderr,
        "port": port,
    }


def test_the_server_advertises_the_four_channels_with_their_schemas(watched):
    ch = {c["topic"]: c for c in watched["subs"].values()}
    assert ch[live.TOPIC_WORLD]["schemaName"] == "foxglove.SceneUpdate"
    assert ch[live.TOPIC_WORLD]["encoding"] == "protobuf" == ch[live.TOPIC_PATH]["encoding"]
    assert ch[live.TOPIC_PROGRESS]["encoding"] == "json" == ch[live.TOPIC_SCALARS]["encoding"]
    assert set(json.loads(ch[live.TOPIC_PROGRESS]["schema"])["properties"]) >= {"episode", "mean_R", "b"}
    assert f"ws://127.0.0.1:{watched['port']}" in watched["stderr"]


def test_the_world_is_the_logged_scene_and_reaches_a_late_client(watched):
    world = config.load_world("worlds/fig1.yaml")
    expected = world_scene(world).SerializeToString()
    assert watched["got"][live.TOPIC_WORLD], "no /world"
    for _, payload in watched["got"][live.TOPIC_WORLD]:
        assert payload == expected
    scene = SceneUpdate.FromString(watched["late"])
    ids = [e.id for e in scene.entities]
    assert ids[0] == "walls" and "start" in ids and "goal" in ids
    assert sum(i.startswith("obstacle/") for i in ids) == len(world.obstacles)
    assert all(e.frame_id == "world" for e in scene.entities)
    walls = scene.entities[0].lines[0]
    assert [(p.x, p.y) for p in walls.points] == [
        (0, 0),
        (world.arena.width, 0),
        (world.arena.width, world.arena.height),
        (0, world.arena.height),
    ]
    start = next(e for e in scene.entities if e.id == "start").spheres[0].pose.position
    assert (start.x, start.y) == tuple(world.start)


def test_the_path_is_one_episode_from_start_towards_the_goal(watched):
    world = config.load_world("worlds/fig1.yaml")
    paths = watched["got"][live.TOPIC_PATH]
    assert len(paths) >= 3
    for t_ns, payload in paths:
        (e,) = SceneUpdate.FromString(payload).entities
        assert e.id == "path" and e.frame_id == "world"
        meta = {kv.key: kv.value for kv in e.metadata}
        assert 0 <= int(meta["episode"]) < N and meta["arrived"] in {"True", "False"}
        line = e.lines[0]
        assert line.type == LinePrimitive.LINE_STRIP
        assert (line.points[0].x, line.points[0].y) == tuple(world.start)
        assert 2 <= len(line.points) <= world.max_steps + 1
        assert abs(e.timestamp.ToNanoseconds() - t_ns) == 0


def test_progress_and_scalars_decode_field_by_field(watched):
    progress = [json.loads(p) for _, p in watched["got"][live.TOPIC_PROGRESS]]
    scalars = [json.loads(p) for _, p in watched["got"][live.TOPIC_SCALARS]]
    assert len(progress) >= 3 and len(scalars) >= 3
    episodes = [p["episode"] for p in progress]
    assert episodes == sorted(episodes) and 0 < episodes[0] and episodes[-1] <= N
    for p in progress:
        assert p["total"] == N and p["window"] == 10_000
        assert len(p["b"]) == 3 and all(np.isfinite(p["b"]))
        assert 0 <= p["mean_R"] < 100 and p["episodes_per_second"] > 0
    for s in scalars:
        assert 0 < s["episodes"] <= 1000 and s["episode"] <= N
        assert 0 <= s["collision_rate"] <= 1 and 0 <= s["arrival_rate"] <= 1
        assert s["mean_R"] >= 0 and s["mean_steps"] > 0
        assert {"mean_R_time", "mean_R_dist"} <= set(s)
    assert scalars[-1]["episode"] == progress[-1]["episode"]


def test_the_rate_is_bounded_whatever_the_episode_rate(watched):
    for topic in (live.TOPIC_PATH, live.TOPIC_PROGRESS, live.TOPIC_SCALARS):
        times = np.array([t for t, _ in watched["got"][topic]], dtype=np.int64)
        gaps = np.diff(times) / 1e9
        assert gaps.min() >= 0.9 / live.RATE_HZ, (topic, gaps.min())


def test_the_rate_reaches_its_bound_when_chunks_come_faster(monkeypatch):
    """On a simulated clock, chunks every 30 ms for 3 s: about RATE_HZ sends a second, never more."""
    clock = [0.0]
    monkeypatch.setattr(live, "time", SimpleNamespace(monotonic=lambda: clock[0], time_ns=time.time_ns))
    server = live.LiveServer(config.load_world("worlds/fig1.yaml"), port=0)
    sent: dict[str, list[float]] = {}

    class Recorder:
        def __init__(self, topic: str) -> None:
            self.topic = topic

        def log(self, msg, log_time: int) -> None:
            sent.setdefault(self.topic, []).append(clock[0])

    try:
        server.ch_path, server.ch_progress = Recorder(live.TOPIC_PATH), Recorder(live.TOPIC_PROGRESS)
        server.ch_scalars = Recorder(live.TOPIC_SCALARS)
        batch, state = _big_batch(10, 5), SimpleNamespace(episode=10, b=np.ones(3))
        for i in range(100):
            clock[0] = 0.03 * i
            server.publish(batch, state, 1000, 1.0)
    finally:
        server.stop()
    seconds = 0.03 * 99
    for topic in (live.TOPIC_PATH, live.TOPIC_PROGRESS, live.TOPIC_SCALARS):
        times = np.array(sent[topic])
        assert np.diff(times).min() >= 1 / live.RATE_HZ - 1e-9, topic  # never faster than the bound
        assert len(times) >= 0.5 * live.RATE_HZ * seconds, (topic, len(times))  # and not far slower


def test_a_weight_field_run_publishes_the_start_cells_b(monkeypatch):
    """A field's b is (cells, 3): progress carries the row the log records, not a crash."""
    server = live.LiveServer(config.load_world("worlds/fig1.yaml"), port=0)
    sent = []
    monkeypatch.setattr(server, "ch_progress", SimpleNamespace(log=lambda msg, log_time: sent.append(msg)))
    try:
        batch = _big_batch(10, 5)
        batch.b_after[:10] = [1.5, 0.5, 2.5]
        server.publish(batch, SimpleNamespace(episode=10, b=np.ones((4, 3))), 1000, 1.0)
    finally:
        server.stop()
    assert [m["b"] for m in sent] == [[1.5, 0.5, 2.5]]


def test_the_log_is_written_as_without_live(watched):
    from pathplan_cli.runlog import read_log

    assert read_log(watched["out"]).episodes == N


def test_a_port_in_use_is_exit_2_and_leaves_no_run_directory(tmp_path):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        res = invoke("learn", world, "-n", 100, "-q", "--no-plots", "-o", tmp_path / "run", "--live", "--port", port)
    refused(res, "--live", f"127.0.0.1:{port}", "in use")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "host, words",
    [("no-such-host.invalid", ["no-such-host.invalid", "lookup"]), ("192.0.2.1", ["192.0.2.1", "assign"])],
)
def test_a_bad_host_is_exit_2_naming_it(tmp_path, host, words):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    res = invoke("learn", world, "-n", 100, "-q", "--no-plots", "-o", tmp_path / "run", "--live", "--host", host)
    refused(res, "--live", *words)
    assert not (tmp_path / "run").exists()


def test_the_server_binds_to_loopback_by_default():
    server = live.LiveServer(config.load_world("worlds/fig1.yaml"), port=0)
    try:
        assert server.url == f"ws://127.0.0.1:{server.port}"
        with pytest.raises(OSError):  # not on any other address of this machine
            other = socket.gethostbyname(socket.gethostname())
            if other.startswith("127."):
                raise OSError("no other address")
            socket.create_connection((other, server.port), timeout=2).close()
    finally:
        server.stop()


def _big_batch(n: int = 1000, steps: int = 500) -> EpisodeBatch:
    b = EpisodeBatch.empty(n, steps)
    b.n = n
    b.steps[:] = steps
    b.positions[:] = np.random.default_rng(0).uniform(0, 100, b.positions.shape)
    return b


def _publish_loop(server, count: int) -> float:
    batch, state = _big_batch(), SimpleNamespace(episode=1000, b=np.ones(3))
    t0 = time.perf_counter()
    for _ in range(count):
        server.publish(batch, state, 2_000_000, 1.0)
    return time.perf_counter() - t0


def test_a_client_that_never_reads_does_not_slow_the_producer(monkeypatch):
    """~15 kB paths unthrottled: far more than the socket buffers hold; logging must not wait for the client."""
    monkeypatch.setattr(live, "RATE_HZ", 1e12)
    server = live.LiveServer(config.load_world("worlds/fig1.yaml"), port=0)
    alone = _publish_loop(server, 300)
    ids = [server.ch_world.id(), server.ch_path.id(), server.ch_progress.id(), server.ch_scalars.id()]
    stalled = stalled_client(server.port, ids)
    try:
        end = time.monotonic() + 10
        while not server.ch_path.has_sinks():  # the subscription has arrived
            assert time.monotonic() < end
            time.sleep(0.01)
        with_stalled = _publish_loop(server, 3000)  # ~45 MB towards a client reading nothing
        assert with_stalled / 3000 < 3 * alone / 300 + 1e-3, (alone, with_stalled)
    finally:
        t0 = time.monotonic()
        server.stop()
        assert time.monotonic() - t0 < live.STOP_WAIT + 1  # stopping does not wait for the stalled client either
        stalled.close()


def test_a_run_with_a_stalled_and_a_vanished_client_finishes(tmp_path):
    port = free_port()
    proc = start_learn(port, tmp_path / "run", "worlds/fig1.yaml", "-n", 20_000)

    async def clients():
        ws = await connect(port)
        subs = await subscribe(ws, TOPICS)
        ids = [c["id"] for c in subs.values()]
        stalled = stalled_client(port, ids)
        await asyncio.wait_for(ws.recv(), 30)
        ws.transport.abort()  # gone without a close frame
        return stalled

    stalled = asyncio.run(clients())
    try:
        _, stderr = proc.communicate(timeout=180)
    finally:
        stalled.close()
    assert proc.returncode == 0, stderr
    assert "internal error" not in stderr


def test_a_resumed_run_can_be_watched_too(tmp_path):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    out = tmp_path / "run"
    assert invoke("learn", world, "-n", 1000, "-q", "--no-plots", "-o", out).exit_code == 0
    res = invoke("learn", "--resume", out, "-n", 3000, "-q", "--no-plots", "--live", "--port", 0)
    assert res.exit_code == 0, res.output
    assert "live: ws://127.0.0.1:" in res.output
