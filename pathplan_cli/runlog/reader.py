"""Reading a run's log: :func:`read_log` -> :class:`LogData` (docs/log-schema.md).

Files are read in the order they were written; each through its index when it
has one (a damaged chunk is skipped, the others kept) and streamed up to its
last complete chunk when it has none (a killed writer), see
:mod:`pathplan_cli.runlog.chunks`. ``LogData.notes`` says what was recovered from
which file. The scalars of every ``/episode`` message are decoded in bulk
(:mod:`pathplan_cli.runlog.decode`); a full episode is read again on demand.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.config import Experiment, World, parse
from pathplan_cli.config.limits import MAX_EPISODES
from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog import decode
from pathplan_cli.runlog.chunks import Scan, chunks, messages, why
from pathplan_cli.runlog.files import FILE_GLOB, TOPIC_CONFIG, TOPIC_EPISODE, TOPIC_PROGRESS, log_files, log_time

_FIELDS = tuple(n for n in decode.SCALARS.names if n != "file")
"""The per-episode arrays of :class:`LogData`."""


@dataclass
class LogData:
    """A run's log as arrays, one row per episode, sorted by episode index, without duplicates.

    index, steps, arrived, arrival_time (-1 on timeout), n_collisions: (n,) ints/bools;
    min_clearance [world units], R, R_time, R_dist: (n,) floats; b_before, b_after,
    eligibility: (n, 3) in the order (goal, smth, clsn); interaction_b_before, interaction_b_after:
    (n, 2), a team's (b_rep, b_att), 0 where the term is absent. files: the MCAP files read;
    notes: what the reader had to recover or skip (empty for a clean log);
    wall_duration: seconds of writing, summed over files (None if unknown).
    """

    run_dir: Path
    files: list[Path]
    world: World
    experiment: Experiment
    config: dict[str, Any]
    index: np.ndarray
    steps: np.ndarray
    arrived: np.ndarray
    arrival_time: np.ndarray
    n_collisions: np.ndarray
    min_clearance: np.ndarray
    R: np.ndarray
    R_time: np.ndarray
    R_dist: np.ndarray
    b_before: np.ndarray
    b_after: np.ndarray
    eligibility: np.ndarray
    interaction_b_before: np.ndarray
    interaction_b_after: np.ndarray
    notes: list[str] = field(default_factory=list)
    wall_duration: float | None = None
    progress: list[dict] = field(default_factory=list)
    file_configs: list[dict | None] = field(default_factory=list)
    """Per file of ``files``: the world and experiment it names (``/config`` or its metadata), or None."""
    _file_of: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]

    def __len__(self) -> int:
        return len(self.index)

    @property
    def episodes(self) -> int:
        return len(self.index)

    def final_weights(self) -> list[float]:
        """The last logged weights, every column: b1..b3, then a team's interaction weights present."""
        extra = dict(zip(("rep", "att"), self.interaction_b_after[-1].tolist(), strict=True))
        return [*self.b_after[-1].tolist(), *(extra[name] for name, _ in self.experiment.objective.interaction_terms())]

    def episode(self, k: int) -> dict:
        """Episode ``k`` in full, in the shape of ``EpisodeBatch.episode``; PathplanError if absent."""
        pos = int(np.searchsorted(self.index, k))
        if pos >= len(self.index) or self.index[pos] != k:
            lo, hi = (int(self.index[0]), int(self.index[-1])) if len(self.index) else (0, -1)
            raise PathplanError(
                f"{self.run_dir}: episode {k} is not in the log (episodes {lo}..{hi}, {len(self)} logged)"
            )
        f = self.files[int(self._file_of[pos])]
        data = _find_episode(f, int(k))
        if data is None:
            raise PathplanError(f"{f}: episode {k} could not be read again (file changed since it was scanned?)")
        return decode.message_to_dict(decode.parse(data))


# ------------------------------------------------------------------- one file
def _scan_file(path: Path, fid: int) -> tuple[Scan, list[np.ndarray]]:
    """Every ``/episode`` scalar row of one file (a part per chunk), plus its config, progress and
    state. If the index led to damaged chunks, a streaming pass is tried too; the better one wins."""
    scan, parts = _scan_pass(path, fid, True)
    if scan.indexed and scan.damaged_chunks:
        scan2, parts2 = _scan_pass(path, fid, False)
        if sum(map(len, parts2)) > sum(map(len, parts)):
            return scan2, parts2
    return scan, parts


def _scan_pass(path: Path, fid: int, use_index: bool) -> tuple[Scan, list[np.ndarray]]:
    scan = Scan(path)
    parts = []
    channels: dict[int, str] = {}
    try:
        with open(path, "rb") as fh:
            for chunk, index in chunks(fh, scan, channels, use_index):
                try:
                    msgs = messages(chunk, channels, index)
                except Exception as err:  # noqa: BLE001 - a damaged chunk
                    scan.damaged(err)
                    if not scan.indexed:
                        break  # streaming: what follows a damaged chunk cannot be trusted
                    continue
                for data in msgs.datas(TOPIC_CONFIG)[:1] if scan.config is None else []:
                    scan.config = _json(data)
                scan.progress += [p for data in msgs.datas(TOPIC_PROGRESS) if (p := _json(data)) is not None]
                starts, ends, _ = msgs.of(TOPIC_EPISODE)
                if len(starts):
                    rows, bad = decode.rows_in(msgs.data, starts, ends, fid)
                    scan.bad_messages += bad
                    parts.append(rows)
    except OSError as err:
        scan.error = why(err)
    return scan, parts


def _columns(parts: list[np.ndarray]) -> dict[str, np.ndarray]:
    """The rows of every part as one contiguous array per field (no structured copy in between)."""
    parts = parts or [np.zeros(0, decode.SCALARS)]
    return {name: np.concatenate([p[name] for p in parts]) for name in decode.SCALARS.names}


def _increasing(idx: np.ndarray) -> bool:
    return bool((idx[1:] > idx[:-1]).all())


def _json(data: bytes) -> dict | None:
    try:
        d = json.loads(data)
    except ValueError:
        return None
    return d if isinstance(d, dict) else None


def _find_episode(path: Path, k: int) -> bytes | None:
    """Wire bytes of episode ``k`` from one file; only chunks whose time range holds it are
    opened. Located through the index, else (no index, or a damaged one) by streaming."""
    return _find_in(path, k, True) or _find_in(path, k, False)


def _find_in(path: Path, k: int, use_index: bool) -> bytes | None:
    t = log_time(k)
    channels: dict[int, str] = {}
    try:
        with open(path, "rb") as fh:
            for chunk, index in chunks(fh, Scan(path), channels, use_index):
                if TOPIC_EPISODE in channels.values() and not (chunk.message_start_time <= t <= chunk.message_end_time):
                    continue  # (an older file may declare its channels inside its first chunk)
                try:
                    msgs = messages(chunk, channels, index)
                    starts, ends, times = msgs.of(TOPIC_EPISODE)
                    for i in np.flatnonzero(times == t).tolist():
                        data = msgs.data[starts[i] : ends[i]]
                        if decode.parse(data).index == k:
                            return data
                except Exception:  # noqa: BLE001 - damaged chunk: look in the next one
                    continue
    except OSError:
        return None
    return None


def _config_of(scan: Scan) -> dict | None:
    if scan.config and "world" in scan.config and "experiment" in scan.config:
        return scan.config
    md = scan.metadata
    if md and "world" in md and "experiment" in md:
        try:
            return {
                "world": json.loads(md["world"]),
                "experiment": json.loads(md["experiment"]),
                "format": md.get("format"),
                "pathplan_version": md.get("pathplan_version"),
            }
        except ValueError:
            return None
    return None


def _ranges(idx: np.ndarray) -> str:
    """``[0,1,2,5,6]`` -> ``"0..2, 5..6"`` (at most a few ranges)."""
    if len(idx) == 0:
        return "none"
    breaks = np.flatnonzero(np.diff(idx) != 1)
    return _spans(np.r_[idx[0], idx[breaks + 1]], np.r_[idx[breaks], idx[-1]])


def _spans(starts: np.ndarray, ends: np.ndarray) -> str:
    """Ranges ``starts[i]..ends[i]`` (inclusive) as text, at most a few of them."""
    parts = [f"{a}..{b}" if a != b else f"{a}" for a, b in zip(starts.tolist(), ends.tolist())]
    return ", ".join(parts[:5]) + (f", ... ({len(parts)} ranges)" if len(parts) > 5 else "")


def _file_notes(f: Path, scan: Scan, index: np.ndarray) -> list[str]:
    """What was recovered from one file (``index``: its episodes), if anything was amiss."""
    notes = []
    read = len(index)
    span = f"episodes {_ranges(index if _increasing(index) else np.unique(index))}" if read else "no episodes"
    if scan.indexed:
        if scan.damaged_chunks:
            notes.append(
                f"{f.name}: {scan.damaged_chunks} damaged chunk(s) skipped [{scan.error}]; "
                f"recovered {read} episodes ({span})"
            )
        elif scan.expected is not None and scan.expected != read + scan.bad_messages:
            notes.append(f"{f.name}: its index lists {scan.expected} episodes but {read} were read")
    elif scan.complete and scan.error is None:
        notes.append(f"{f.name}: its index is unusable; read from the start: recovered {read} episodes ({span})")
    else:
        what = "damaged at its end" if scan.complete else "incomplete (writer interrupted, or a damaged chunk)"
        notes.append(
            f"{f.name}: {what}: recovered {read} episodes ({span}) "
            f"up to the last complete chunk [{scan.error or 'no footer'}]"
        )
    if scan.bad_messages:
        notes.append(f"{f.name}: skipped {scan.bad_messages} undecodable /episode messages")
    return notes


# --------------------------------------------------------------------- the run
def _missing(idx: np.ndarray, scans: list[Scan], expect: int | None) -> list[str]:
    """The episodes absent from ``idx`` (sorted, unique) among ``0 .. end - 1``: at the start, between
    and at the end, ``end`` being the most of the last logged, the files' own ``/progress`` counts
    (up to MAX_EPISODES) and ``expect`` (what the run's checkpoint counts)."""
    last = int(idx[-1]) + 1 if len(idx) else 0
    counts = [p.get("episodes") for s in scans for p in s.progress]
    claimed = max((c for c in counts if type(c) is int and 0 < c <= MAX_EPISODES), default=0)
    end = max(last, claimed, expect or 0)
    prev, nxt = np.r_[-1, idx], np.r_[idx, end]
    gap = nxt - prev > 1
    if not gap.any():
        return []
    lo, hi = prev[gap] + 1, nxt[gap] - 1
    why = f" (the checkpoint counts {expect:,})" if expect is not None and expect > last else ""
    return [f"{int((hi - lo + 1).sum()):,} episodes missing from the log: {_spans(lo, hi)}{why}"]


def read_log(run_dir: str | Path, expect: int | None = None) -> LogData:
    """Read every log file of ``run_dir`` (or one ``.mcap`` file) as one log.

    Files are read in the order they were written; an episode logged twice (a
    resume that overlapped) keeps its later copy. A file cut short (a killed
    writer) is read up to its last complete chunk; ``notes`` says how many
    episodes were recovered and from which file. Raises PathplanError when
    there is no log, or nothing in it can be read. ``expect``: the episodes the run's
    checkpoint counts; any of them not in the log is reported missing, as a gap is.
    """
    run_dir = Path(run_dir)
    files = log_files(run_dir)
    if not files:
        raise PathplanError(f"{run_dir}: no log here (expected {FILE_GLOB} files written by `pathplan learn`)")
    notes: list[str] = []
    parts: list[np.ndarray] = []
    scans = []
    cfg: dict | None = None
    cfg_file: Path | None = None
    file_configs: list[dict | None] = []
    for fid, f in enumerate(files):
        scan, file_parts = _scan_file(f, fid)
        scans.append(scan)
        parts += file_parts
        notes += _file_notes(f, scan, np.concatenate([p["index"] for p in file_parts] or [np.zeros(0, np.int64)]))
        c = _config_of(scan)
        file_configs.append(c)
        if c is not None:
            if cfg is None:
                cfg, cfg_file = c, f
            elif c.get("world") != cfg.get("world"):
                notes.append(f"{f.name}: its world differs from {cfg_file.name}'s; using {cfg_file.name}'s")
    if cfg is None:
        raise PathplanError(
            f"{run_dir}: nothing recoverable: no file names its world and experiment "
            f"({'; '.join(n for n in notes) or 'empty log'})"
        )
    try:
        world = parse(World, cfg["world"], f"{cfg_file} (/config world)")
        experiment = parse(Experiment, cfg["experiment"], f"{cfg_file} (/config experiment)")
    except PathplanError as err:
        raise PathplanError(f"{cfg_file}: the logged world or experiment is not valid: {err}") from None

    rows = _columns(parts)
    del parts
    n = len(rows["index"])
    if n and not _increasing(rows["index"]):
        rev = rows["index"][::-1]
        _, first_rev = np.unique(rev, return_index=True)  # sorted by index; last copy wins
        keep = n - 1 - first_rev
        dup = n - len(keep)
        if dup:
            notes.append(f"{dup} episodes were logged more than once (a resumed run); kept the later copy")
        rows = {name: a[keep] for name, a in rows.items()}
    notes += _missing(rows["index"], scans, expect)
    if not len(rows["index"]) and not any(s.error for s in scans):
        notes.append("the log holds no episodes")

    wall, known = 0.0, False
    for s in scans:
        t0 = (s.config or {}).get("wall_time")
        ts = [p.get("wall_time") for p in s.progress if isinstance(p.get("wall_time"), (int, float))]
        if isinstance(t0, (int, float)) and ts:
            wall += max(ts) - t0
            known = True
    return LogData(
        run_dir=run_dir,
        files=files,
        world=world,
        experiment=experiment,
        config=cfg,
        **{name: rows[name] for name in _FIELDS},
        notes=notes,
        wall_duration=wall if known else None,
        progress=[p for s in scans for p in s.progress],
        file_configs=file_configs,
        _file_of=rows["file"],
    )
