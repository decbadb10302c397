"""The readers' former home: every public name now lives in :mod:`trispline_cad.readers`
(one module per format family) and is re-exported here for existing imports."""

from .readers import (
    GRID_FORMATS,
    GRID_READERS,
    MAX_NODES,
    MAX_READ_BYTES,
    GridReader,
    RasterNote,
    ReaderNote,
    holds_points,
    holds_scattered,
    iter_scattered,
    load_grid,
    load_points,
    load_scattered,
)

__all__ = [
    "load_grid",
    "load_points",
    "holds_points",
    "load_scattered",
    "iter_scattered",
    "holds_scattered",
    "MAX_NODES",
    "MAX_READ_BYTES",
    "GRID_FORMATS",
    "GRID_READERS",
    "GridReader",
    "RasterNote",
    "ReaderNote",
]
