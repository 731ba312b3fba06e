"""``pathplan learn --live``: a Foxglove WebSocket server streaming a run as it learns (docs/live.md).

The server is foxglove-sdk's, in a context of its own, so nothing it does
touches the MCAP log. Four channels:

- ``/world`` (``foxglove.SceneUpdate``, protobuf): sent to every client that
  subscribes to it, and again every :data:`WORLD_EVERY` seconds;
- ``/live/path`` (``foxglove.SceneUpdate``): the path of the latest episode;
- ``/live/progress`` (JSON): episode, total, mean R over the last window, b;
- ``/live/scalars`` (JSON): means over the episodes of the latest chunk.

The producer throttles by wall time: at most :data:`RATE_HZ` messages per
second on each of the last three, whatever the episode rate. Logging only
queues a message; the SDK drops the oldest for a client that does not read
(``message_backlog_size``), so a slow or gone client never holds up learning;
stopping does not wait for one either (:meth:`LiveServer.stop`).
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from pathplan_cli.config import World
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog.scenes import path_scene, world_scene

RATE_HZ = 10.0
"""At most this many messages per second on /live/path, /live/progress and /live/scalars."""
WORLD_EVERY = 2.0
"""Seconds between re-sends of /world (besides one on every subscription to it)."""
STOP_WAIT = 2.0
"""Seconds :meth:`LiveServer.stop` waits for the server to close its connections."""
BACKLOG = 64
"""Messages queued per client before the oldest is dropped (the SDK's default is 1024)."""

TOPIC_WORLD = "/world"
TOPIC_PATH = "/live/path"
TOPIC_PROGRESS = "/live/progress"
TOPIC_SCALARS = "/live/scalars"

PROGRESS_SCHEMA = {
    "type": "object",
    "properties": {
        "episode": {"type": "integer", "description": "episodes done"},
        "total": {"type": "integer", "description": "episodes of the run"},
        "mean_R": {"type": "number", "description": "mean R over the last `window` episodes"},
        "window": {"type": "integer"},
        "b": {
            "type": "array",
            "items": {"type": "number"},
            "description": "b1, b2, b3 (a weight field: the start cell's, as the log records)",
        },
        "episodes_per_second": {"type": "number"},
    },
}
SCALARS_SCHEMA = {
    "type": "object",
    "properties": {
        "episode": {"type": "integer", "description": "the last episode of the chunk (1-based count)"},
        "episodes": {"type": "integer", "description": "episodes the means are over"},
        "mean_R": {"type": "number"},
        "mean_R_time": {"type": "number"},
        "mean_R_dist": {"type": "number"},
        "collision_rate": {"type": "number", "description": "fraction of episodes with a collision"},
        "arrival_rate": {"type": "number"},
        "mean_steps": {"type": "number"},
    },
}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None  # JSON has no nan


class LiveServer:
    """The server and its channels; :meth:`publish` is the learning loop's per-chunk hook."""

    def __init__(self, world: World, host: str = "127.0.0.1", port: int = 8765, window: int = 10_000) -> None:
        import foxglove
        from foxglove.websocket import ServerListener

        self.ctx = foxglove.Context()
        scene = foxglove.Schema(
            name="foxglove.SceneUpdate",
            encoding="protobuf",
            data=build_file_descriptor_set(SceneUpdate).SerializeToString(),
        )

        def channel(topic: str, schema, encoding: str):
            return foxglove.Channel(topic, schema=schema, message_encoding=encoding, context=self.ctx)

        def json_schema(name: str, s: dict):
            return foxglove.Schema(name=name, encoding="jsonschema", data=json.dumps(s).encode())

        self.ch_world = channel(TOPIC_WORLD, scene, "protobuf")
        self.ch_path = channel(TOPIC_PATH, scene, "protobuf")
        self.ch_progress = channel(TOPIC_PROGRESS, json_schema("pathplan.LiveProgress", PROGRESS_SCHEMA), "json")
        self.ch_scalars = channel(TOPIC_SCALARS, json_schema("pathplan.LiveScalars", SCALARS_SCHEMA), "json")
        self.world_bytes = world_scene(world).SerializeToString()
        self.window = window
        live = self

        class Latch(ServerListener):
            def on_subscribe(self, client, channel) -> None:  # the late joiner gets the world at once
                if channel.id == live.ch_world.id():
                    live.ch_world.log(live.world_bytes, log_time=time.time_ns())

        try:
            self.server = foxglove.start_server(
                name="pathplan learn",
                host=host,
                port=port,
                context=self.ctx,
                server_listener=Latch(),
                message_backlog_size=BACKLOG,
            )
        except RuntimeError as e:
            reason = str(e).removeprefix("FoxgloveError: ")
            raise PathplanError(f"--live: cannot listen on {host}:{port}: {reason}") from None
        self.host = host
        self.t_start = time.monotonic()
        self.last = -np.inf
        self.last_world = -np.inf
        self.episode0: int | None = None

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    def publish(self, batch: EpisodeBatch, state, total: int, mean_R: float) -> None:
        """After every chunk: send if 1/RATE_HZ s have passed since the last send, else return at once."""
        now = time.monotonic()
        if self.episode0 is None:
            self.episode0 = state.episode - batch.n
        if now - self.last < 1.0 / RATE_HZ:
            return
        self.last = now
        t = time.time_ns()
        if now - self.last_world >= WORLD_EVERY:
            self.last_world = now
            self.ch_world.log(self.world_bytes, log_time=t)
        n = batch.n
        i = n - 1
        info = {"episode": int(batch.index[i]), "R": f"{batch.R[i]:.4g}", "arrived": bool(batch.arrived[i])}
        path = path_scene(batch, i, t, info)
        self.ch_path.log(path.SerializeToString(), log_time=t)
        elapsed = max(now - self.t_start, 1e-9)
        progress = {
            "episode": int(state.episode),
            "total": int(total),
            "mean_R": _finite(mean_R),
            "window": self.window,
            # a weight field's (or per-robot) b: the row the log records, the start cell's (robot 0's)
            "b": [float(x) for x in (state.b if np.ndim(state.b) == 1 else batch.b_after[i])],
            "episodes_per_second": (state.episode - self.episode0) / elapsed,
        }
        self.ch_progress.log(progress, log_time=t)
        scalars = {
            "episode": int(state.episode),
            "episodes": n,
            "mean_R": float(batch.R[:n].mean()),
            "mean_R_time": float(batch.R_time[:n].mean()),
            "mean_R_dist": float(batch.R_dist[:n].mean()),
            "collision_rate": float(batch.collided[:n].any(axis=1).mean()),
            "arrival_rate": float(batch.arrived[:n].mean()),
            "mean_steps": float(batch.steps[:n].mean()),
        }
        self.ch_scalars.log(scalars, log_time=t)

    def stop(self) -> None:
        """Stop, waiting at most :data:`STOP_WAIT` s: the SDK's stop waits for a client that does not read,
        for ever; a stop still waiting is left to the daemon thread and ends with the process."""
        t = threading.Thread(target=self.server.stop, name="live-stop", daemon=True)
        t.start()
        t.join(STOP_WAIT)

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
