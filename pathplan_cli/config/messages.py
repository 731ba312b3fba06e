"""Pydantic's ValidationError as data for people: each problem's field path and what was wrong
(for an unknown key the nearest known one, "did you mean"), rendered under a name the caller
chooses (a file's field path, or the command-line flag that set the field)."""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

from pathplan_cli.config.models import Circle, Polygon, Rectangle, World
from pathplan_cli.errors import PathplanError

_OBSTACLES = {"rectangle": Rectangle, "circle": Circle, "polygon": Polygon}

SHOWN_CHARS = 80
"""Longest rendering of a user's value inside a message."""

MAX_MESSAGES = 8
"""Errors listed for one file; the rest are counted."""

_repr = reprlib.Repr()
_repr.maxlevel, _repr.maxlist, _repr.maxtuple, _repr.maxdict = 3, 6, 6, 4
_repr.maxstring = _repr.maxother = SHOWN_CHARS


def shown(value: Any) -> str:
    """``repr(value)`` in at most about :data:`SHOWN_CHARS` characters, never building the whole of it.

    Long strings end in "... (N characters)", long collections in "... (N items)".
    """
    if isinstance(value, str):
        if len(value) <= SHOWN_CHARS:
            return repr(value)
        return f"{value[: SHOWN_CHARS - 20]!r}… ({len(value):,} characters)"
    text = _repr.repr(value)  # elides deep or long parts with "..."
    if len(text) > SHOWN_CHARS:
        text = text[: SHOWN_CHARS - 20] + "…"
    if isinstance(value, (list, tuple, dict, set)) and ("..." in text or text.endswith("…")):
        text += f" ({len(value):,} items)"
    return text


def _model_at(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model class that holds the field at ``loc`` (for "did you mean")."""
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if part in _OBSTACLES and model is World:
            model = _OBSTACLES[part]
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        ann = field.annotation
        inner = getattr(ann, "__args__", None)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            model = ann
        elif inner and isinstance(inner[0], type) and issubclass(inner[0], BaseModel):
            model = inner[0]
        elif part == "obstacles":
            model = World  # resolved by the tag that follows
        else:
            return None
    return model


def format_loc(loc: tuple[Any, ...]) -> str:
    """``("objective", "weights", 1)`` -> ``objective.weights[1]`` (pydantic's union tags left out)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _OBSTACLES:
            continue  # the discriminator tag pydantic inserts
        else:
            name = str(part)
            out += ("." if out else "") + (name if len(name) <= 40 else f"{name[:30]}… ({len(name):,} characters)")
    return out or "(top level)"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a config: the field's path and what is wrong with it."""

    loc: tuple[Any, ...]
    """The field's path, e.g. ``("learning", "epsilon")``; ``()`` for the whole document."""
    text: str
    unknown: bool = False
    """An unknown key: ``text`` is the hint after its name."""

    def line(self, name: Callable[[tuple[Any, ...]], str] = format_loc) -> str:
        """The problem as one line, its field called ``name(loc)``."""
        if self.unknown:
            return f"unknown key `{name(self.loc)}`{self.text}"
        return f"`{name(self.loc)}`: {self.text}" if self.loc else self.text


class InvalidConfig(PathplanError):
    """A document that does not validate: ``source`` (a file, or the command line) and its problems."""

    def __init__(self, source: str, what: str, problems: list[Problem], name=format_loc) -> None:
        self.source, self.what, self.problems = source, what, problems
        lines = [p.line(name) for p in problems[:MAX_MESSAGES]]
        if len(problems) > MAX_MESSAGES:
            lines.append(f"… and {len(problems) - MAX_MESSAGES:,} more errors")
        super().__init__(f"{source}: {what}\n" + "\n".join(f"  - {m}" for m in lines))


def problems(model: type[BaseModel], err: ValidationError) -> list[Problem]:
    """One :class:`Problem` per error of ``err`` raised validating ``model``."""
    found = []
    listed: set[type[BaseModel]] = set()  # models whose known keys were listed once already
    for e in err.errors():
        loc = tuple(e["loc"])
        if e["type"] == "extra_forbidden":
            holder = _model_at(model, loc)
            hint = ""
            if holder is not None:
                close = difflib.get_close_matches(str(loc[-1])[:100], list(holder.model_fields), n=1)
                if close:
                    hint = f" (did you mean `{close[0]}`?)"
                if holder not in listed:
                    listed.add(holder)
                    hint += f"; known keys: {', '.join(holder.model_fields)}"
            found.append(Problem(loc, hint, unknown=True))
        elif e["type"] == "missing":
            found.append(Problem(loc, "required field is missing"))
        elif e["type"] == "union_tag_invalid":
            got = shown(e["input"].get("type"))
            found.append(Problem((*loc, "type"), f"expected one of 'rectangle', 'circle', 'polygon', got {got}"))
        elif e["type"] == "union_tag_not_found":
            found.append(Problem(loc, "needs a `type` (rectangle, circle or polygon)"))
        else:
            text = e["msg"].removeprefix("Value error, ")
            got = e.get("input")
            found.append(Problem(loc, text + ("" if isinstance(got, dict) else f", got {shown(got)}")))
    return found
