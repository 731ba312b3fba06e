"""Pydantic's ValidationError as messages for people: the field's path, what was wrong,
and for an unknown key the nearest known one ("did you mean")."""

from __future__ import annotations

import difflib
import reprlib
from typing import Any

from pydantic import BaseModel, ValidationError

from pathplan_cli.config.models import Circle, Polygon, Rectangle, World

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


def _format_loc(loc: tuple[Any, ...]) -> str:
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


def messages(model: type[BaseModel], err: ValidationError) -> list[str]:
    """One line per error of ``err`` raised validating ``model``, naming the field."""
    msgs = []
    listed: set[type[BaseModel]] = set()  # models whose known keys were listed once already
    for e in err.errors():
        loc = tuple(e["loc"])
        where = _format_loc(loc)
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
            msgs.append(f"unknown key `{where}`{hint}")
        elif e["type"] == "missing":
            msgs.append(f"`{where}`: required field is missing")
        elif e["type"] == "union_tag_invalid":
            msgs.append(
                f"`{where}.type`: expected one of 'rectangle', 'circle', 'polygon', got {shown(e['input'].get('type'))}"
            )
        elif e["type"] == "union_tag_not_found":
            msgs.append(f"`{where}`: needs a `type` (rectangle, circle or polygon)")
        else:
            text = e["msg"].removeprefix("Value error, ")
            got = e.get("input")
            got_s = "" if isinstance(got, dict) else f", got {shown(got)}"
            msgs.append(f"{text}{got_s}" if not loc else f"`{where}`: {text}{got_s}")
    if len(msgs) > MAX_MESSAGES:
        msgs = msgs[:MAX_MESSAGES] + [f"… and {len(msgs) - MAX_MESSAGES:,} more errors"]
    return msgs
