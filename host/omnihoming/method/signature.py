"""What the place library keeps per place for locating, computed once when the place is recorded.

* ``features`` — the scan's features as a float64 table (n, 9) in ``match.feature_arrays``' field
  order: rotation vote and verification read this instead of parsing the stored scan's JSON.
* ``cells`` — each feature's appearance, quantised: the sign of its gradient g, the normalised
  intensities either side (``i_l``, ``i_r``) and its range, first as small integer ``codes``
  (1/``CODE_I`` σ, ``CODE_R_MM``), then as one cell id (int32 on disk) on a grid of ``CELL_I`` and
  ``CELL_R`` code units. None of them depends on the robot's heading; the bag-of-edges first stage
  of ``locate`` reads the cells of every place, and a query feature *finds* a place when one of
  the place's features lies in its cell or a neighbouring one (docs/LOCATE.md says why this stage
  and with what result).

``VERSION`` numbers this definition: the library recomputes a stored signature of another version
from its scan rather than compare it (``places.PlaceLibrary.signatures``).
"""

import numpy as np

from omnihoming.method.match import FIELDS

#: Bumped whenever anything below changes what a signature holds.
VERSION = 1
#: Code units: intensities (σ) × CODE_I and ranges / CODE_R_MM, each into an int8.
CODE_I = 20.0
CODE_R_MM = 50.0
#: First-stage cells, in code units: 0.3 σ of intensity, 500 mm of range.
CELL_I = 6
CELL_R = 10

_G, _IL, _IR, _R = (FIELDS.index(k) for k in ("g", "i_l", "i_r", "r_mm"))


def feature_table(scan):
    """The features of a ``scanfile.Scan`` (None: none) as a (n, 9) float64 array
    (``match.feature_arrays``' field order)."""
    feats = (scan.features or []) if scan is not None else []
    if not feats:
        return np.zeros((0, len(FIELDS)))
    return np.array([[getattr(f, name) for name in FIELDS] for f in feats], np.float64)


def arrays_from_table(table):
    """``match.feature_arrays``' dict from a ``feature_table``."""
    t = np.asarray(table, np.float64).reshape(-1, len(FIELDS))
    return {name: t[:, k] for k, name in enumerate(FIELDS)}


def feature_codes(table):
    """int16 (n, 4) codes of a feature table: sign(g), i_l·CODE_I, i_r·CODE_I, r̂/CODE_R_MM − 128."""
    t = np.asarray(table, np.float64).reshape(-1, len(FIELDS))
    out = np.empty((len(t), 4), np.int16)
    out[:, 0] = np.sign(t[:, _G])
    out[:, 1] = np.clip(np.rint(t[:, _IL] * CODE_I), -127, 127)
    out[:, 2] = np.clip(np.rint(t[:, _IR] * CODE_I), -127, 127)
    out[:, 3] = np.clip(np.rint(t[:, _R] / CODE_R_MM), 0, 255) - 128
    return out


#: Cells along each coordinate (i_l, i_r, r) and the flat id layout (sign × i_l × i_r × r).
# (one spare cell either side, so a neighbour never wraps into the next coordinate)
_N_I = 256 // CELL_I + 3
_N_R = 256 // CELL_R + 3


def cells(codes):
    """Flat first-stage cell id (int64, in [0, N_CELLS)) of each code row; a feature without an
    echo (r̂ = 0) or with g = 0 gets −1 (it finds nothing and is found by nothing)."""
    c = np.asarray(codes, np.int64).reshape(-1, 4)
    ci_l = (c[:, 1] + 128) // CELL_I + 1
    ci_r = (c[:, 2] + 128) // CELL_I + 1
    cr = (c[:, 3] + 128) // CELL_R + 1
    flat = (((c[:, 0] > 0) * _N_I + ci_l) * _N_I + ci_r) * _N_R + cr
    return np.where((c[:, 0] != 0) & (c[:, 3] > -128), flat, -1)


def neighbour_cells(codes):
    """(n, 27) cell ids of each code row's cell and its 26 neighbours (same sign)."""
    base = cells(codes)
    d = np.array([-1, 0, 1])
    off = ((d[:, None, None] * _N_I + d[None, :, None]) * _N_R + d[None, None, :]).reshape(-1)
    return np.where(base[:, None] >= 0, base[:, None] + off[None, :], -1)


def table_blob(table):
    """A feature table as stored: little-endian float64, row after row."""
    return np.asarray(table, "<f8").tobytes()


def table_from_blob(blob):
    return np.frombuffer(blob, "<f8").reshape(-1, len(FIELDS))


def table_damage(blob):
    """Why a stored feature table is not one (another tool's write, a damaged page), or None."""
    if not isinstance(blob, bytes) or len(blob) % (8 * len(FIELDS)):
        return "its feature table is not rows of %d numbers" % len(FIELDS)
    if not np.isfinite(np.frombuffer(blob, "<f8")).all():
        return "its feature table holds values that are not numbers"
    return None


def cells_damage(blobs):
    """(index, why) of the first stored cells blob that is not one, or None: a blob of whole
    int32s, each a cell id or −1 (vectorised over all of them; the index only when one is bad)."""
    try:
        lens = np.fromiter(map(len, blobs), np.int64, len(blobs))
        joined = b"".join(blobs)
    except TypeError:  # a value that is not a blob (SQLite would hold a number or NULL)
        return next(k for k, b in enumerate(blobs) if not isinstance(b, bytes)), \
            "its signature is not a blob"
    if (lens % 4).any():
        return int(np.argmax(lens % 4 != 0)), "its signature is not whole cell ids"
    cells_all = np.frombuffer(joined, "<i4")
    bad = (cells_all < -1) | (cells_all >= N_CELLS)
    if bad.any():
        ends = np.cumsum(lens // 4)
        return int(np.searchsorted(ends, int(np.argmax(bad)), side="right")), \
            "its signature holds cell ids out of range"
    return None


def cells_blob(table):
    """The first-stage cells of a feature table as stored: little-endian int32, one per feature."""
    return cells(feature_codes(table)).astype("<i4").tobytes()


def cells_concat(blobs):
    """All places' cells as one int32 array and each place's [start, end) offsets into it."""
    lens = np.array(list(map(len, blobs)), np.int64) // 4
    ends = np.cumsum(lens)
    return np.frombuffer(b"".join(blobs), "<i4"), ends - lens, ends


#: Number of distinct cell ids (the size of a lookup table over them).
N_CELLS = 2 * _N_I * _N_I * _N_R
