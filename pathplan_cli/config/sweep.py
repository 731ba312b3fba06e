"""The sweep spec: worlds x a grid over dotted experiment keys, validated before any run.

    name: seeds                        # names the sweep's output directory
    worlds: [fig1, "worlds/*.yaml"]    # paths or globs (relative to the spec's folder) or bundled names
    experiment: paper                  # a path or bundled name, or an inline experiment mapping
    planner: paper                     # or orca: every point an ORCA evaluation (runs.orca_eval)
    episodes: 100000                   # learning.episodes of every run (orca: its episodes, default `window`)
    grid:                              # every combination of these ...
      learning.seed: [0, 1, 2]
    zip:                               # ... times each group of these, advanced together
      - {policy.temperature: [2, 5], learning.epsilon: [1.0e-5, 2.0e-5]}

An optional section (``objective.weight_field``, ``objective.interaction``) may be
swept whole: each value ``null`` (the section absent) or a mapping of the section.

:func:`load_sweep` resolves it into a :class:`Sweep`: the worlds loaded and
valid, one validated :class:`Point` per run. Every error names the spec file.
"""

from __future__ import annotations

import difflib
import glob
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field

from pathplan_cli.config.experiment import Experiment
from pathplan_cli.config.limits import MAX_SWEEP_RUNS
from pathplan_cli.config.load import load_experiment, load_world, parse, read_yaml
from pathplan_cli.config.models import World, _Strict
from pathplan_cli.errors import PathplanError

Values = Annotated[list[Any], Field(min_length=1)]


class SweepSpec(_Strict):
    """The file as written."""

    name: str = "sweep"
    """Short name of the sweep."""
    description: str = ""
    """Free text."""
    worlds: Annotated[list[str], Field(min_length=1)]
    """World files: paths or globs relative to the spec's folder, or bundled names."""
    experiment: str | dict[str, Any] = "paper"
    """The base experiment: a path (relative to the spec's folder), a bundled name, or a mapping."""
    planner: Literal["paper", "orca"] = "paper"
    """``paper``: every point a learning run; ``orca``: an ORCA evaluation of ``episodes`` episodes
    seeded with ``learning.seed`` (``pathplan evaluate WORLD --planner orca``)."""
    episodes: Annotated[int, Field(gt=0, strict=True)] | None = None
    """Episodes per run (default: the experiment's ``learning.episodes``; ORCA's: ``window``)."""
    grid: dict[str, Values] = {}
    """Dotted experiment key -> values; every combination is a run."""
    zip: list[dict[str, Values]] = []
    """Groups of keys whose value lists advance together (equal lengths)."""
    window: Annotated[int, Field(gt=0, strict=True)] = 10_000
    """Episodes in the last window the summary averages over."""


@dataclass(frozen=True)
class Point:
    """One run of the sweep: a world, the swept values, the experiment they make."""

    name: str
    """Run directory name, from the world and the parameters."""
    world_file: str
    world: World
    params: dict[str, Any]
    experiment: Experiment


@dataclass(frozen=True)
class Sweep:
    spec: SweepSpec
    source: Path
    keys: list[str]
    """The swept keys, in the spec's order."""
    points: list[Point]


def _check_key(key: str, source: str) -> None:
    """A dotted key must name a leaf of Experiment ("did you mean" otherwise)."""
    model: type[BaseModel] = Experiment
    parts = key.split(".")
    for i, part in enumerate(parts):
        fields = model.model_fields
        if part not in fields:
            close = difflib.get_close_matches(part, list(fields), n=1)
            hint = f" (did you mean `{'.'.join([*parts[:i], close[0]])}`?)" if close else ""
            raise PathplanError(f"{source}: unknown experiment key `{key}`{hint}; known keys here: {', '.join(fields)}")
        ann = fields[part].annotation
        is_model = isinstance(ann, type) and issubclass(ann, BaseModel)
        if i < len(parts) - 1 and not is_model:
            raise PathplanError(f"{source}: `{'.'.join(parts[: i + 1])}` is a value, it has no `{parts[i + 1]}`")
        if i == len(parts) - 1 and is_model:
            raise PathplanError(f"{source}: `{key}` is a section; sweep one of its keys: {', '.join(ann.model_fields)}")
        if is_model:  # an optional section (weight_field, interaction) is a value: null or a mapping
            model = ann


def _world_files(spec: SweepSpec, base: Path, source: str) -> list[str]:
    """Every world file the spec names, one per run name; globs must match something."""
    files: list[str] = []
    for entry in spec.worlds:
        if glob.has_magic(entry):
            found = sorted(glob.glob(str(base / entry)))
            if not found:
                raise PathplanError(f"{source}: `worlds`: the glob {entry!r} matches no file (in {base})")
            files.extend(found)
        else:
            local = base / entry
            files.append(str(local) if local.is_file() else entry)
    seen: dict[str, str] = {}
    for f in files:
        stem = Path(f).stem
        if stem in seen and seen[stem] != f:
            raise PathplanError(f"{source}: two worlds named {stem!r} ({seen[stem]}, {f}); run names must differ")
        seen.setdefault(stem, f)
    return list(seen.values())


def _worlds(files: list[str], source: str) -> list[tuple[str, World]]:
    """The worlds loaded and validated."""
    out = []
    for f in files:
        try:
            out.append((f, load_world(f)))  # a world that fails validation stops here
        except PathplanError as err:
            raise PathplanError(f"{source}: `worlds`: {err}") from None
    return out


def _experiment(spec: SweepSpec, base: Path, source: str) -> Experiment:
    if isinstance(spec.experiment, dict):
        return parse(Experiment, spec.experiment, f"{source}: experiment")
    local = base / spec.experiment
    try:
        return load_experiment(local if local.is_file() else spec.experiment)
    except PathplanError as err:
        raise PathplanError(f"{source}: `experiment`: {err}") from None


def _combinations(spec: SweepSpec, source: str, worlds: int) -> tuple[list[str], list[dict[str, Any]]]:
    """The swept keys and every combination of their values (grid product x zip groups), counted
    first: ``worlds`` x the combinations must be at most :data:`MAX_SWEEP_RUNS` before any is built."""
    axes: list[list[dict[str, Any]]] = [[{k: v} for v in vals] for k, vals in spec.grid.items()]
    keys = list(spec.grid)
    for i, group in enumerate(spec.zip):
        if not group:
            raise PathplanError(f"{source}: `zip[{i}]` is empty")
        lengths = {k: len(v) for k, v in group.items()}
        if len(set(lengths.values())) > 1:
            raise PathplanError(f"{source}: `zip[{i}]`: the value lists must have one length, got {lengths}")
        n = next(iter(lengths.values()))
        axes.append([{k: group[k][j] for k in group} for j in range(n)])
        keys.extend(group)
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise PathplanError(f"{source}: {', '.join(dup)} swept twice (in `grid` and `zip`, or in two groups)")
    if not axes:
        raise PathplanError(
            f"{source}: the grid is empty: give `grid` (or `zip`) at least one key, e.g. learning.seed: [0]"
        )
    for k in keys:
        _check_key(k, source)
    _check_runs(math.prod(len(a) for a in axes), worlds, source)
    return keys, [dict(kv for d in combo for kv in d.items()) for combo in itertools.product(*axes)]


def _check_runs(combinations: int, worlds: int, source: str) -> None:
    """The runs of a sweep (worlds x combinations) are at most :data:`MAX_SWEEP_RUNS`."""
    runs = combinations * worlds
    if runs > MAX_SWEEP_RUNS:
        raise PathplanError(
            f"{source}: {worlds:,} world(s) x {combinations:,} combinations of `grid` and `zip` = {runs:,} runs, "
            f"more than the limit of {MAX_SWEEP_RUNS:,} runs of one sweep; sweep fewer values"
        )


def _with(exp: Experiment, params: dict[str, Any], episodes: int | None, where: str) -> Experiment:
    data = exp.model_dump()
    for key, value in params.items():
        *path, leaf = key.split(".")
        node = data
        for p in path:
            node = node[p]
        node[leaf] = value
    if episodes is not None:
        data["learning"]["episodes"] = episodes
    return parse(Experiment, data, where)


def _fmt(v: Any) -> str:
    if isinstance(v, dict):  # an optional section swept whole: its keys and values
        return ",".join(f"{k}-{_fmt(x)}" for k, x in v.items()) or "default"
    if isinstance(v, list | tuple):
        return ",".join(_fmt(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def run_name(world_file: str, params: dict[str, Any], keys: list[str]) -> str:
    """``<world>/<key>=<value>_...``: a key by its last part unless two swept keys share it."""
    last = [k.split(".")[-1] for k in keys]
    label = {k: (s if last.count(s) == 1 else k) for k, s in zip(keys, last)}
    parts = [f"{label[k]}={_fmt(params[k])}" for k in keys]
    return f"{Path(world_file).stem}/" + re.sub(r"[^A-Za-z0-9.,=+_-]", "_", "_".join(parts))


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep spec; every run's experiment is built and checked here."""
    path = Path(path)
    source = str(path)
    raw = read_yaml(path)
    if isinstance(raw, dict) and {"methods", "cases"} <= raw.keys():
        raise PathplanError(
            f"{source}: a study of tunes (`methods`, `cases`), not a sweep: run it with `pathplan report tuning {path}`"
        )
    spec = parse(SweepSpec, raw, source)
    base = path.parent
    files = _world_files(spec, base, source)
    keys, combos = _combinations(spec, source, len(files))
    exp = _experiment(spec, base, source)
    worlds = _worlds(files, source)
    episodes = spec.window if spec.planner == "orca" and spec.episodes is None else spec.episodes
    points = []
    for f, world in worlds:
        for params in combos:
            where = f"{source}: the run {run_name(f, params, keys)}"
            e = _with(exp, params, episodes, where)
            points.append(Point(run_name(f, params, keys), f, world, params, e))
    names = [p.name for p in points]
    if len(set(names)) < len(names):
        clash = next(n for n in names if names.count(n) > 1)
        raise PathplanError(f"{source}: two runs would share the directory {clash!r}; use values that print apart")
    return Sweep(spec, path, keys, points)


# ---------------------------------------------------------------------- a study of tunes
class TuneCase(_Strict):
    """Tunes of one set of worlds: every method and seed of the study at each budget."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$")]
    """Names the case's folder of the study's output."""
    worlds: str | Annotated[list[str], Field(min_length=1)]
    """World files (relative to the spec's folder) or bundled names, or the name of a ``world_sets`` entry."""
    each: bool = False
    """Tune each world alone (a folder ``<name>/<world>`` each) instead of all together."""
    budgets: Annotated[list[Annotated[int, Field(gt=0, strict=True)]], Field(min_length=1)]
    holdout: Annotated[int, Field(gt=0, strict=True)] = 10_000
    """Held-out episodes per world per scored weight vector."""
    n: Annotated[int, Field(gt=0, strict=True)] = 100
    """Episodes per world per score of the black-box tuners."""
    box: tuple[Annotated[float, Field(gt=0)], Annotated[float, Field(gt=0)]] = (0.01, 100.0)
    """``[LO, HI]``: every weight searched log-uniformly in it (``pathplan tune --box``)."""


class TuneStudySpec(_Strict):
    """The file as written (``experiments/sweeps/tuning.yaml``)."""

    name: str = "tuning"
    description: str = ""
    experiment: str = "paper"
    methods: Annotated[list[str], Field(min_length=1)]
    """Names of tuning methods (``learn.tuners.REGISTRY``), checked with each tune's options."""
    seeds: Annotated[list[Annotated[int, Field(ge=0, strict=True)]], Field(min_length=1)]
    world_sets: dict[str, Annotated[list[str], Field(min_length=1)]] = {}
    cases: Annotated[list[TuneCase], Field(min_length=1)]


@dataclass(frozen=True)
class TuneGroup:
    """One set of worlds tuned together: its folder under the study's output, its files and settings."""

    name: str
    files: list[str]
    budgets: list[int]
    holdout: int
    n: int
    box: tuple[float, float] = (0.01, 100.0)


@dataclass(frozen=True)
class TuneStudy:
    spec: TuneStudySpec
    source: Path
    experiment: Experiment
    groups: list[TuneGroup]
    """In the order run."""


def load_tune_study(path: str | Path) -> TuneStudy:
    """Read and validate a tune study: every world and the experiment loaded, every name resolved."""
    path = Path(path)
    source = str(path)
    spec = parse(TuneStudySpec, read_yaml(path), source)
    base = path.parent
    exp = _experiment(SweepSpec(worlds=["-"], experiment=spec.experiment), base, source)
    groups = []
    for i, case in enumerate(spec.cases):
        names = case.worlds
        if isinstance(names, str):
            if names not in spec.world_sets:
                raise PathplanError(f"{source}: `cases[{i}].worlds`: no world set {names!r} in `world_sets`")
            names = spec.world_sets[names]
        files = _world_files(SweepSpec(worlds=names), base, f"{source}: `cases[{i}]`")
        _worlds(files, f"{source}: `cases[{i}]`")
        if case.each:
            groups += [
                TuneGroup(f"{case.name}/{Path(f).stem}", [f], case.budgets, case.holdout, case.n, case.box)
                for f in files
            ]
        else:
            groups.append(TuneGroup(case.name, files, case.budgets, case.holdout, case.n, case.box))
    return TuneStudy(spec, path, exp, groups)
