"""Position-dependent weights ``b_k(x, y)`` (Sect. 4.3): a field of ``nx x ny`` equal cells.

The arena ``[0, W] x [0, H]`` is cut into ``nx`` columns and ``ny`` rows; the
robot at ``r_t`` uses the weights of the cell it stands in. Cells are numbered
``c = ix * ny + iy`` (``ix`` along x from 0 at ``x = 0``), so a field's weights
``(nx * ny, 3)`` reshape to ``[ix][iy][k]``. A global run is the field of
``1 x 1`` cells, and every formula below reduces to the paper's.

A team's per-robot weights (``kind: robot``, ``docs/model.md`` section 13) are the
field whose cell is the robot: ``(R, 3 + m)``, row ``i`` robot ``i``'s.
"""

from __future__ import annotations

import math

import numpy as np


def cell_1d(x: float, side: float, n: int) -> int:
    """``floor(x * n / side)`` clamped to ``[0, n - 1]`` (a point on a boundary belongs to the cell above it;
    a position outside the arena, after a collision, to the nearest edge cell)."""
    i = math.floor(x * n / side)
    return min(max(i, 0), n - 1)


def cell_of(x: float, y: float, W: float, H: float, nx: int, ny: int) -> int:
    """The cell ``c = ix * ny + iy`` holding ``(x, y)``."""
    return cell_1d(x, W, nx) * ny + cell_1d(y, H, ny)


def start_field(weights, cells: tuple[int, int]) -> np.ndarray:
    """Every cell's weights at ``weights`` (n,): shape ``(nx * ny, n)``."""
    nx, ny = cells
    return np.tile(np.asarray(weights, dtype=float), (nx * ny, 1))


def as_field(b: np.ndarray) -> np.ndarray:
    """Weights ``(n,)`` (global) or ``(C, n)`` (a field) as ``(C, n)``: a view, no copy."""
    b = np.asarray(b, dtype=float)
    return b.reshape(-1, b.shape[-1])


def centres(W: float, H: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres along x (nx,) and y (ny,) [world units]."""
    return (np.arange(nx) + 0.5) * W / nx, (np.arange(ny) + 0.5) * H / ny


def field_doc(b: np.ndarray, cells: tuple[int, int], initial) -> dict:
    """``weights.json``'s ``field`` entry: ``cells``, ``initial`` and ``final`` as ``[ix][iy][k]``."""
    nx, ny = cells
    n = len(initial)
    return {
        "kind": "step",
        "cells": [nx, ny],
        "initial": start_field(initial, cells).reshape(nx, ny, n).tolist(),
        "final": as_field(b).reshape(nx, ny, n).tolist(),
    }


def robot_field_doc(b: np.ndarray, names, initial) -> dict:
    """``weights.json``'s ``field`` entry of per-robot weights: ``robots`` (names), ``initial``
    and ``final`` as ``[i][k]``, row ``i`` robot ``i``'s."""
    b = np.asarray(b, dtype=float)
    return {
        "kind": "robot",
        "robots": list(names),
        "initial": np.tile(np.asarray(initial, dtype=float), (len(b), 1)).tolist(),
        "final": b.tolist(),
    }


def flat(doc_field: dict, key: str = "final") -> np.ndarray:
    """A ``field`` entry's weights: a ``step`` field's ``[ix][iy][k]`` as ``(nx * ny, 3 + m)``, cell
    ``ix * ny + iy``; a ``robot`` field's ``[i][k]`` as ``(R, 3 + m)``."""
    b = np.asarray(doc_field[key], dtype=float)
    return b if doc_field.get("kind") == "robot" else b.reshape(-1, b.shape[-1])
