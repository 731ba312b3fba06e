"""Reading configuration: YAML files, bundled worlds and experiments, validation into models.

A bad file raises :class:`~pathplan_cli.errors.PathplanError` whose message names
the file, the field and what was expected.
"""

from __future__ import annotations

import difflib
import os
import stat
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from pathplan_cli.config import limits as lim
from pathplan_cli.config.experiment import Experiment
from pathplan_cli.config.messages import InvalidConfig, problems
from pathplan_cli.config.models import World
from pathplan_cli.errors import PathplanError

_KINDS = {
    stat.S_ISDIR: "a directory",
    stat.S_ISCHR: "a character device",
    stat.S_ISBLK: "a block device",
    stat.S_ISFIFO: "a named pipe",
    stat.S_ISSOCK: "a socket",
}


def parse(model: type[BaseModel], data: Any, source: str) -> Any:
    """Validate ``data`` (already-parsed YAML) as ``model``; errors name ``source`` and, as
    :class:`~pathplan_cli.config.messages.InvalidConfig`, carry each field's path."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise PathplanError(
            f"{source}: expected a mapping of keys to values at the top level, got {type(data).__name__}"
        )
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise InvalidConfig(source, f"invalid {model.__name__.lower()} file", problems(model, err)) from None


def read_text(path: Path) -> str:
    """The UTF-8 text of the regular file ``path``, at most :data:`~pathplan_cli.config.limits.MAX_FILE_BYTES`.

    Never opens anything but a regular file (a FIFO would block, ``/dev/zero`` never
    ends) and never reads more than the limit plus one byte.
    """
    try:
        st = os.stat(path)
        if stat.S_ISREG(st.st_mode):
            with open(path, "rb") as f:
                if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # replaced since the stat
                    raise PathplanError(f"{path}: not a regular file")
                data = f.read(lim.MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise PathplanError(f"{path}: no such file") from None
    except NotADirectoryError:
        raise PathplanError(f"{path}: no such file (a part of the path is a file, not a directory)") from None
    except PermissionError:
        raise PathplanError(f"{path}: permission denied (the file cannot be read by this user)") from None
    except OSError as err:
        raise PathplanError(f"{path}: cannot be read ({err.strerror or err.__class__.__name__})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS.items() if test(st.st_mode)), "not a regular file")
        raise PathplanError(f"{path}: is {kind}, not a file; give a world or experiment YAML file")
    if len(data) > lim.MAX_FILE_BYTES:
        raise PathplanError(
            f"{path}: larger than the limit of {lim.MAX_FILE_BYTES:,} bytes (1 MiB) for a world or experiment file"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise PathplanError(
            f"{path}: not a text file (byte 0x{data[err.start]:02x} at position {err.start:,} is not UTF-8)"
        ) from None


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml where installed: ~5x faster


class _TooBig(Exception):
    """A YAML limit was passed; the message says which."""


def _check_expansion(text: str) -> None:
    """Count nesting and every node with its aliases expanded, from the event stream.

    Aliases are allowed (an anchor shared by two fields is ordinary YAML), but what
    they expand to counts: a "billion laughs" file stops at
    :data:`~pathplan_cli.config.limits.MAX_YAML_NODES`. One pass over the events, no
    recursion, nothing built; syntax errors surface here as ``yaml.YAMLError``.
    """
    anchors: dict[str, int] = {}  # anchor -> nodes it stands for, expanded
    stack: list[list[Any]] = [[0, None]]  # open collections: [nodes so far, anchor]
    for event in yaml.parse(text, Loader=_LOADER):
        if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            stack.append([1, event.anchor])
            if len(stack) - 1 > lim.MAX_YAML_DEPTH:
                raise _TooBig(f"nested deeper than the limit of {lim.MAX_YAML_DEPTH} levels{_at(event)}")
            continue
        if isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            size, anchor = stack.pop()
        elif isinstance(event, yaml.ScalarEvent):
            size, anchor = 1, event.anchor
        elif isinstance(event, yaml.AliasEvent):
            if any(a == event.anchor for _, a in stack):
                raise _TooBig(f"an alias refers to the collection that holds it{_at(event)}")
            size, anchor = anchors.get(event.anchor, 0), None  # an undefined one is the loader's error
        else:
            continue
        if anchor is not None:
            anchors[anchor] = size
        stack[-1][0] += size
        if stack[-1][0] > lim.MAX_YAML_NODES:
            raise _TooBig(
                f"aliases expand to more than the limit of {lim.MAX_YAML_NODES:,} values{_at(event)} "
                "(write the values out, or share fewer)"
            )


def _at(event: Any) -> str:
    mark = getattr(event, "start_mark", None)
    return f" at line {mark.line + 1}" if mark else ""


def read_yaml(path: Path) -> Any:
    """The parsed YAML of ``path``; unreadable, oversized or malformed files raise PathplanError."""
    text = read_text(path)
    try:
        _check_expansion(text)
        return yaml.load(text, Loader=_LOADER)
    except _TooBig as err:
        raise PathplanError(f"{path}: {err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = str(getattr(err, "problem", None) or err)
        problem = problem if len(problem) <= 200 else problem[:180] + "…"
        raise PathplanError(f"{path}: not valid YAML{where}: {problem}") from None
    except (ValueError, OverflowError) as err:  # e.g. an integer of 5,000 digits, a date in month 13
        raise PathplanError(f"{path}: a value cannot be read ({str(err)[:120]})") from None


def _bundled_dirs(kind: str) -> list[Path]:
    """``pathplan_cli/data/<kind>`` of an installed package, then ``<kind>/`` beside the package in a source tree."""
    package = Path(__file__).resolve().parents[1]  # .../pathplan_cli
    return [package / "data" / kind, package.parent / kind]


def bundled(kind: str) -> dict[str, Path]:
    """Bundled ``worlds`` or ``experiments``: name -> file (installed package or source tree); the
    team worlds (several robots) are in ``worlds/teams/``, beside the one-robot worlds."""
    found: dict[str, Path] = {}
    for d in _bundled_dirs(kind):
        if d.is_dir():
            for f in sorted(d.glob("*.yaml")) + sorted(d.glob("teams/*.yaml")):  # teams: several robots
                found.setdefault(f.stem, f)
    return found


def resolve(kind: str, name: str | Path) -> Path:
    """The file the user named; if it does not exist, the bundled file of that name."""
    path = Path(name)
    if path.exists():
        return path
    stem = path.stem if path.suffix in (".yaml", ".yml") else path.name
    ships = bundled(kind)
    if stem in ships and (path.parent.name in ("", kind) or path.parent == Path(".")):
        return ships[stem]
    known = ", ".join(ships) or "none"
    close = difflib.get_close_matches(stem, list(ships), n=1)
    hint = f"; did you mean `{close[0]}`?" if close else ""
    raise PathplanError(f"{name}: no such file, and no bundled {kind[:-1]} of that name (bundled: {known}){hint}")


def load_world(name: str | Path) -> World:
    """A world file, or a bundled world by name."""
    path = resolve("worlds", name)
    return parse(World, read_yaml(path), str(path))


def load_experiment(name: str | Path) -> Experiment:
    """An experiment file, or a bundled experiment by name."""
    path = resolve("experiments", name)
    return parse(Experiment, read_yaml(path), str(path))


def check_together(world: World, experiment: Experiment, world_file: str | Path, experiment_file: str | Path) -> None:
    """What neither file is wrong alone but the two are together, naming both (as ``Scene.build`` refuses it)."""
    f, o = experiment.objective.weight_field, experiment.objective
    if f is not None and f.kind == "robot" and world.robots is None and o.interaction is None:
        raise PathplanError(
            f"{experiment_file}: `objective.weight_field`: kind `robot` gives each robot of a team its own "
            f"weights, but the world {world_file} ({world.name}) has one robot (a team is a world with `robots:`)"
        )


def dump(obj: BaseModel) -> str:
    """The resolved object as YAML (every default written out), loadable by ``parse``."""
    return yaml.safe_dump(obj.model_dump(mode="json"), sort_keys=False)
