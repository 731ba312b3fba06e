"""Writing a run's log: :class:`RunLog`, one MCAP file after another (docs/log-schema.md).

Writing happens on a writer thread fed by a bounded queue: ``write(batch)``
copies the batch and returns; the thread encodes the batch at once
(:func:`schema.encode_batch`, a team's robots included), hands the messages to the
file in bulk (:class:`~pathplan_cli.runlog.mcapfile.McapFile`: zstd, 1 MiB chunks) and
flushes every ``flush_every`` episodes, so a run that is interrupted (Ctrl-C, SIGTERM,
SIGKILL) leaves a log readable up to its last flushed chunk. The world and experiment
are also in each file's ``pathplan`` metadata record, written before any chunk, so a
log killed before its first flush still names them.
"""

from __future__ import annotations

import json
import os
import queue
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from pathplan_cli import __version__
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import is_team
from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog import field as field_log
from pathplan_cli.runlog import schema
from pathplan_cli.runlog.files import (
    FORMAT,
    NS_PER_EPISODE,
    TOPIC_CONFIG,
    TOPIC_EPISODE,
    TOPIC_PATH,
    TOPIC_PROGRESS,
    TOPIC_WORLD,
    file_name,
    log_files,
    log_time,
    next_seq,
)
from pathplan_cli.runlog.mcapfile import McapFile
from pathplan_cli.runlog.scenes import path_scene, world_scene


def _config_json(world: World, experiment: Experiment, first_episode: int | None) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "pathplan_version": __version__,
        "world": world.model_dump(mode="json"),
        "experiment": experiment.model_dump(mode="json"),
        "first_episode": first_episode,
        "wall_time": time.time(),
    }


class _LogFile:
    """One MCAP file of the run (used by the writer thread only)."""

    def __init__(self, path: Path, world: World, experiment: Experiment, chunk_size: int, compression: str):
        self.path = path
        self.world, self.experiment = world, experiment
        self.stream = open(path, "xb")  # never overwrite a log
        w = self.w = McapFile(self.stream, f"pathplan {__version__}", chunk_size, compression)
        scene_fds = build_file_descriptor_set(SceneUpdate).SerializeToString()
        ids = {
            "episode": w.register_schema(schema.EPISODE, "protobuf", schema.file_descriptor_set()),
            "scene": w.register_schema("foxglove.SceneUpdate", "protobuf", scene_fds),
            "config": w.register_schema(schema.CONFIG, "jsonschema", schema.CONFIG_SCHEMA),
            "progress": w.register_schema(schema.PROGRESS, "jsonschema", schema.PROGRESS_SCHEMA),
        }
        self.ch_config = w.register_channel(TOPIC_CONFIG, "json", ids["config"])
        self.ch_world = w.register_channel(TOPIC_WORLD, "protobuf", ids["scene"])
        self.ch_episode = w.register_channel(TOPIC_EPISODE, "protobuf", ids["episode"])
        self.ch_path = w.register_channel(TOPIC_PATH, "protobuf", ids["scene"])
        self.ch_progress = w.register_channel(TOPIC_PROGRESS, "json", ids["progress"])
        wf = experiment.objective.weight_field
        if wf is not None and wf.kind == "step":  # a step weight-field run only (not per-robot weights)
            fid = w.register_schema(field_log.SCHEMA, "protobuf", field_log.file_descriptor_set())
            self.ch_field = w.register_channel(field_log.TOPIC_FIELD, "protobuf", fid)
            self.ch_field_scene = w.register_channel(field_log.TOPIC_FIELD_SCENE, "protobuf", ids["scene"])
        w.add_metadata(
            "pathplan",
            {
                "format": FORMAT,
                "pathplan_version": __version__,
                "world": json.dumps(world.model_dump(mode="json")),
                "experiment": json.dumps(experiment.model_dump(mode="json")),
            },
        )
        self.stream.flush()
        self.episodes = 0
        self.started = False

    def begin(self, first_episode: int) -> None:
        """The once-per-file messages, stamped at the file's first episode."""
        t = log_time(first_episode)
        cfg = json.dumps(_config_json(self.world, self.experiment, first_episode)).encode()
        self.w.add_message(self.ch_config, t, cfg)
        self.w.add_message(self.ch_world, t, world_scene(self.world, t).SerializeToString())
        self.started = True

    def progress(self, episodes: int, b: list[float]) -> None:
        t = log_time(max(episodes - 1, 0))
        msg = json.dumps({"episodes": episodes, "wall_time": time.time(), "b": b}).encode()
        self.w.add_message(self.ch_progress, t, msg)

    def field(self, episodes: int, b: np.ndarray) -> None:
        """``/field`` and ``/field_scene`` after ``episodes`` episodes."""
        t = log_time(max(episodes - 1, 0))
        cells = tuple(self.experiment.objective.weight_field.cells)
        W, H = float(self.world.arena.width), float(self.world.arena.height)
        terms = ["goal", "smth", "clsn"] + [name for name, _ in self.experiment.objective.interaction_terms()]
        self.w.add_message(self.ch_field, t, field_log.encode(episodes, b, cells, W, H, terms))
        up = field_log.scene(b, cells, W, H, self.experiment.objective.weights, t)
        self.w.add_message(self.ch_field_scene, t, up.SerializeToString())

    def finish(self) -> None:
        try:
            if not self.started:
                self.begin(0)
            self.w.finish()
        finally:
            self.stream.close()


@dataclass
class _FlushRequest:
    done: threading.Event
    fsync: bool


@dataclass
class _Field:
    episodes: int
    b: np.ndarray


class RunLog:
    """The MCAP sink of one learning run: ``write(batch)`` after every chunk, then ``close()``.

    run_dir: the run directory (created if missing); world, experiment: the
    resolved objects, written into every file. path_every: a ``/path`` scene
    for every episode whose index is a multiple of it (0: none) and for the
    last one. episodes_per_file: start a new file after that many episodes
    (None: one file per session). flush_every: close the chunk and flush the
    file at least every that many episodes [episodes]. append: continue a run
    whose directory already holds a log (a resume): the next file number is
    used; without it an existing log is an error. queue_size: batches waiting
    for the writer thread before ``write`` blocks (memory bound).

    Usable as a context manager, and as ``learn.run(..., on_chunk=log.on_chunk)``.
    Not thread-safe: one producer.
    """

    def __init__(
        self,
        run_dir: str | Path,
        world: World,
        experiment: Experiment,
        *,
        path_every: int = 1000,
        episodes_per_file: int | None = None,
        flush_every: int = 1000,
        append: bool = False,
        queue_size: int = 4,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
    ):
        if path_every < 0 or flush_every < 1 or (episodes_per_file is not None and episodes_per_file < 1):
            raise PathplanError(
                "RunLog: path_every >= 0, flush_every >= 1 and episodes_per_file >= 1 (or None) expected"
            )
        if compression not in ("zstd", "lz4", "none"):
            raise PathplanError(f"RunLog: compression must be zstd, lz4 or none, got {compression!r}")
        self.run_dir = Path(run_dir)
        try:
            self.run_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise PathplanError(f"{self.run_dir}: cannot create the run directory ({err.strerror})") from None
        existing = log_files(self.run_dir)
        if existing and not append:
            raise PathplanError(f"{self.run_dir}: already holds a log ({existing[-1].name}); resume to append to it")
        self._seq = next_seq(existing)
        self.world, self.experiment = world, experiment
        self.path_every, self.episodes_per_file, self.flush_every = path_every, episodes_per_file, flush_every
        self._chunk_size, self._compression = chunk_size, compression
        self.files: list[Path] = []
        self._file = self._open()  # in the caller's thread: a bad directory fails here, not later
        self._queue: queue.Queue[EpisodeBatch | _Field | _FlushRequest | None] = queue.Queue(maxsize=max(1, queue_size))
        self._error: BaseException | None = None
        self._closed = False
        self.episodes_written = 0
        self._since_flush = 0
        self._last: tuple[int, bytes] | None = None  # last episode and its /path
        self._last_path = -1
        self._last_b: list[float] = list(experiment.objective.initial_weights())
        # a team's messages hold every robot (docs/log-schema.md); the weight columns name their terms
        self._names = [r.name for r in world.team] if is_team(world, experiment) else None
        self._terms = list(schema.TERMS) + [name for name, _ in experiment.objective.interaction_terms()]
        self._thread = threading.Thread(target=self._run, name="pathplan-log-writer", daemon=True)
        self._thread.start()

    # ---------------------------------------------------------------- producer side
    def write(self, batch: EpisodeBatch) -> None:
        """Queue the ``batch.n`` filled rows (copied: the caller may reuse the buffer)."""
        self._check()
        if self._closed:
            raise PathplanError("RunLog: write() after close()")
        if batch.n:
            self._queue.put(batch.copy())

    def flush(self, fsync: bool = False) -> None:
        """Block until every batch written so far is in the file, its chunk closed and handed
        to the OS (survives a killed process); ``fsync``: also wait for the disk. For checkpoints."""
        self._check()
        if self._closed:
            return
        req = _FlushRequest(threading.Event(), fsync)
        self._queue.put(req)
        req.done.wait()
        self._check()

    def write_field(self, episodes: int, b: np.ndarray) -> None:
        """Queue a weight field's ``b`` (C, 3) after ``episodes`` episodes for ``/field``."""
        self._check()
        if not self._closed:
            self._queue.put(_Field(int(episodes), np.array(b, dtype=float)))

    def on_chunk(self, batch: EpisodeBatch, state: Any = None) -> None:
        """``learn.run``'s ``on_chunk`` callback."""
        self.write(batch)

    def close(self) -> None:
        """Drain the queue, write the last path and the index, close the file. Idempotent."""
        if self._closed:
            self._check()
            return
        self._closed = True
        self._queue.put(None)
        self._thread.join()
        self._check()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: Any) -> None:
        if exc[0] is None:
            self.close()
        else:  # keep the original exception; still leave a complete file if possible
            try:
                self.close()
            except PathplanError:
                pass

    def _check(self) -> None:
        if self._error is not None:
            err = self._error
            raise PathplanError(f"{self.run_dir}: writing the log failed: {err.__class__.__name__}: {err}") from err

    # ------------------------------------------------------------------ writer side
    def _open(self) -> _LogFile:
        path = self.run_dir / file_name(self._seq)
        self._seq += 1
        try:
            f = _LogFile(path, self.world, self.experiment, self._chunk_size, self._compression)
        except OSError as err:
            raise PathplanError(f"{path}: cannot create the log file ({err.strerror or err})") from None
        self.files.append(path)
        return f

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                break
            if isinstance(item, _FlushRequest):
                try:
                    if self._error is None:
                        self._flush_now(item.fsync)
                except BaseException as err:
                    self._error = err
                finally:
                    item.done.set()
                continue
            if self._error is not None:
                continue  # keep draining so the producer never blocks
            try:
                if isinstance(item, _Field):
                    if not self._file.started:
                        self._file.begin(max(item.episodes - 1, 0))
                    self._file.field(item.episodes, item.b)
                    continue
                self._write_batch(item)
            except BaseException as err:  # reported to the producer by write()/close()
                self._error = err
        try:
            if self._error is None:
                self._finish_file()
            else:
                self._file.stream.close()
        except BaseException as err:
            self._error = self._error or err

    def _write_batch(self, batch: EpisodeBatch) -> None:
        """Episodes in segments that end at a file limit, a ``/path`` episode or a flush, so
        the file stays in ``log_time`` order and each segment is one bulk append."""
        msgs = schema.encode_batch(batch, self._terms, self._names)
        index = batch.index[: batch.n]
        n = batch.n
        every = self.path_every
        paths = set(np.flatnonzero(index % every == 0).tolist()) if every else set()
        i = 0
        while i < n:
            f = self._file
            if self.episodes_per_file is not None and f.episodes >= self.episodes_per_file:
                self._finish_file()
                f = self._file = self._open()
            if not f.started:
                f.begin(int(index[i]))
            j = min(n, i + self.flush_every - self._since_flush)
            if self.episodes_per_file is not None:
                j = min(j, i + self.episodes_per_file - f.episodes)
            nxt = [p for p in paths if i <= p < j]
            if nxt:
                j = min(nxt) + 1  # the path right after its episode
            f.w.add_messages(f.ch_episode, index[i:j] * NS_PER_EPISODE, msgs[i:j], index[i:j] & 0xFFFFFFFF)
            f.episodes += j - i
            self._since_flush += j - i
            if j - 1 in paths:
                self._write_path(batch, j - 1)
            if self._since_flush >= self.flush_every:
                self._last_b = batch.b_after[j - 1].tolist()
                self._flush(int(index[j - 1]) + 1)
            i = j
        j = n - 1
        self.episodes_written += n
        self._last_b = batch.b_after[j].tolist()
        self._last = (int(index[j]), self._path_update(batch, j))  # the batch's buffers are reused

    @staticmethod
    def _path_info(batch: EpisodeBatch, i: int) -> dict:
        return {
            "episode": int(batch.index[i]),
            "R": round(float(batch.R[i]), 4),
            "arrived": bool(batch.arrived[i]),
            "collisions": len(batch.collision_steps(i)),
            "b": [round(v, 6) for v in batch.b_after[i].tolist()],
        }

    def _path_update(self, batch: EpisodeBatch, i: int) -> bytes:
        """``/path`` of episode ``i`` (stamped at its ``log_time``), serialized: every robot's path."""
        t = log_time(batch.index[i])
        return path_scene(batch, i, t, self._path_info(batch, i)).SerializeToString()

    def _write_path(self, batch: EpisodeBatch, i: int) -> None:
        t = log_time(batch.index[i])
        self._file.w.add_message(self._file.ch_path, t, self._path_update(batch, i))
        self._last_path = int(batch.index[i])

    def _flush(self, episodes: int) -> None:
        self._file.progress(episodes, self._last_b)
        self._file.w.flush()  # closes the chunk and hands it to the OS: survives SIGKILL
        self._since_flush = 0

    def _flush_now(self, fsync: bool) -> None:
        f = self._file
        if f.started and self._since_flush and self._last is not None:
            self._flush(self._last[0] + 1)
        f.stream.flush()
        if fsync:
            os.fsync(f.stream.fileno())

    def _finish_file(self) -> None:
        f = self._file
        if self._last is not None and f.started:
            k, path = self._last
            if self.path_every and self._last_path != k:
                t = log_time(k)
                f.w.add_message(f.ch_path, t, path)
                self._last_path = k
            f.progress(k + 1, self._last_b)
        f.finish()
