r"""Level 0 of the dual paraboloid as a precomputed sparse resampling operator.

Level 0 (:func:`realtime_model.dual_paraboloid.build_level0`) is linear in the equirect's texels:
texel :math:`t` is the Jacobian-weighted mean of ``supersample**2`` bilinear lookups, so

.. math:: L_t = \sum_s W_{ts} L_s, \qquad
          W_{ts} = \frac{\sum_k J_k\,b_{ks}}{\sum_k J_k},

with :math:`b_{ks}` the bilinear weight of source texel :math:`s` in lookup :math:`k`
(:func:`realtime_model.envmap.bilinear_taps`). :math:`W` depends only on the map's size and rotation
and on ``dp.resolution``, ``dp.supersample`` and ``dp.border``, never on the pixels. It is built once
(:func:`build_operator`: the lookups' taps in float32 exactly as the shared lookup computes them,
their weights summed per source texel in float64, duplicates merged) and applied per frame in one
kernel (:func:`apply_operator`): a lane per paraboloid texel reads its row (source index and weight)
and adds weight times the RGBA-packed texel. The per-frame cost is bounded by the distinct source
texels per row, not by the lookups: on a 2048 x 1024 map and 256^2 paraboloids a 4^2 build has
3.2 M entries, an 8^2 build 4.2 M (instead of 8.4 M and 33.5 M lookup taps).

:func:`operator_for` keeps the last few operators in memory, and a caller's store may keep them on
disk (:meth:`ResamplingOperator.to_arrays`, :meth:`ResamplingOperator.from_arrays`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import dual_paraboloid as _dp
from . import envmap as _envmap
from ._dr import Array4f, Float, UInt32, dr, from_numpy

#: Paraboloid texels whose lookups are merged in one pass of the build (bounds its memory).
BUILD_CHUNK_LOOKUPS = 1 << 23
#: Operators kept in memory by :func:`operator_for`.
MEMORY_CACHE_SIZE = 4
#: Version of the operator's construction, part of its key: a stored operator of another version is rebuilt.
OPERATOR_VERSION = 1


def operator_key(width: int, height: int, resolution: int, supersample: int, border: bool,
                 rotation_deg: float) -> tuple:
    """Everything that determines an operator."""
    return (OPERATOR_VERSION, int(width), int(height), int(resolution), int(supersample), bool(border),
            float(rotation_deg))


@dataclass(frozen=True)
class ResamplingOperator:
    """Level 0 of both paraboloids as a sparse matrix in CSR form (module docstring).

    ``row_start`` (``2 R^2 + 1``, uint32): row ``t``'s entries are ``row_start[t]:row_start[t+1]``;
    ``src`` (uint32): equirect texel index (row-major); ``weight`` (float32): the entries, each row
    summing to 1. Rows are the paraboloid texels in :func:`~realtime_model.dual_paraboloid.build_level0`'s
    order (upper hemisphere, then lower, row-major)."""

    key: tuple
    row_start: np.ndarray
    src: np.ndarray
    weight: np.ndarray
    build_seconds: float = 0.0
    _device: list = field(default_factory=list, repr=False, compare=False)

    @property
    def nnz(self) -> int:
        return int(len(self.src))

    @property
    def rows(self) -> int:
        return int(len(self.row_start) - 1)

    def device(self) -> tuple:
        """The operator as the kernel reads it (made once): ``(K, ell_src, ell_weight, rem_start, rem_src,
        rem_weight, row)``. Lane ``i`` computes row ``row[i]``: the lanes take the rows in the order of the
        source texel in the middle of each row (stable), so that the lanes of a packet, and the packets one
        after the other, read neighbouring texels of the map (at 2048 x 1024 and 256^2 from 16^2 lookups,
        six alternating runs on 2 cores: a median of 26.5 ms per frame in the rows' own order, 24.3 ms in this
        one; the same values to the bit, each row being summed in its own order). Each lane's first ``K``
        entries are stored entry-major (entry ``j`` of lane ``i`` at ``j * rows + i``, shorter rows padded
        with weight 0), so that the lanes of a packet read neighbouring addresses and the ``K`` steps
        unroll; the rest of a long row (near the map's poles) stays in CSR form, ``rem_*``, for a loop. ``K``
        is the median row length (it measured fastest)."""
        if not self._device:
            counts_rows = np.diff(self.row_start.astype(np.int64))
            rows = self.rows
            starts_rows = self.row_start[:-1].astype(np.int64)
            if self.nnz:
                mid = self.src[np.minimum(starts_rows + counts_rows // 2, self.nnz - 1)].astype(np.int64)
                row = np.argsort(np.where(counts_rows > 0, mid, -1), kind="stable")
            else:
                row = np.arange(rows)
            counts = counts_rows[row]
            K = int(max(1, np.percentile(counts, 50))) if len(counts) else 1
            j = np.arange(self.nnz) - np.repeat(np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
            lane = np.repeat(np.arange(rows), counts)
            entry = np.repeat(starts_rows[row], counts) + j  # lane-major, each row's entries in its own order
            head = j < K
            ell_src = np.zeros(K * rows, np.uint32)
            ell_w = np.zeros(K * rows, np.float32)
            ell_src[j[head] * rows + lane[head]] = self.src[entry[head]]
            ell_w[j[head] * rows + lane[head]] = self.weight[entry[head]]
            rem_counts = np.maximum(counts - K, 0)
            rem_start = np.concatenate([[0], np.cumsum(rem_counts)]).astype(np.uint32)
            self._device.extend([K, from_numpy(ell_src, UInt32), from_numpy(ell_w), from_numpy(rem_start, UInt32),
                                 from_numpy(self.src[entry[~head]], UInt32), from_numpy(self.weight[entry[~head]]),
                                 from_numpy(row.astype(np.uint32), UInt32)])
        return tuple(self._device)

    def to_arrays(self) -> dict:
        """The operator as plain arrays (for ``np.savez``); :meth:`from_arrays` reads them back."""
        return {"key": np.array(repr(self.key)), "row_start": self.row_start, "src": self.src,
                "weight": self.weight, "build_seconds": np.array(self.build_seconds)}

    @staticmethod
    def from_arrays(arrays, key: tuple) -> "ResamplingOperator":
        """An operator from :meth:`to_arrays`' arrays, checked to be the one of ``key`` and well formed."""
        if str(arrays["key"]) != repr(key):
            raise ValueError(f"stored operator is for {arrays['key']}, not {key!r}")
        row_start = np.asarray(arrays["row_start"], np.uint32)
        src = np.asarray(arrays["src"], np.uint32)
        weight = np.asarray(arrays["weight"], np.float32)
        R, W, H = key[3], key[1], key[2]
        ok = (row_start.ndim == 1 and len(row_start) == 2 * R * R + 1 and row_start[0] == 0
              and np.all(np.diff(row_start.astype(np.int64)) >= 0) and int(row_start[-1]) == len(src) == len(weight)
              and (len(src) == 0 or int(src.max()) < W * H) and np.all(np.isfinite(weight)))
        if not ok:
            raise ValueError("stored operator is malformed")
        return ResamplingOperator(key, row_start, src, weight, float(arrays["build_seconds"]))


def build_operator(width: int, height: int, resolution: int, supersample: int, border: bool = True,
                   rotation_deg: float = 0.0) -> ResamplingOperator:
    """The operator of level 0 (module docstring), built in chunks of paraboloid texels."""
    t0 = time.perf_counter()
    key = operator_key(width, height, resolution, supersample, border, rotation_deg)
    R, sub = int(resolution), int(supersample)
    n_tex = 2 * R * R
    per = sub * sub
    chunk = max(1, BUILD_CHUNK_LOOKUPS // (4 * per))
    WH = int(width) * int(height)
    counts, srcs, weights = [], [], []
    for a in range(0, n_tex, chunk):
        b = min(n_tex, a + chunk)
        # one lane per (texel, sub-sample); the sub-sample's indices are arrays, and the chunk's first texel an
        # opaque input, so one kernel serves every chunk (a literal made one kernel per chunk: 64 at 512^2)
        lane = dr.arange(UInt32, (b - a) * per)
        tex = dr.opaque(UInt32, a) + lane // per
        k = lane % per
        d, J = _dp.subsample(tex, (k // sub, k % sub), R, sub, border)
        i00, i01, i10, i11, fx, fy = _envmap.texel_coords(width, height, rotation_deg, d)
        dr.eval(J, i00, i01, fx, fy)
        J = np.asarray(J, np.float64)
        row = np.repeat(np.arange(b - a, dtype=np.int64), per)
        den = np.bincount(row, weights=J, minlength=b - a)
        # consecutive lookups of a texel (its sub-sample grid, row by row) that fall in the same cell (the
        # same four texels) merge first, without sorting: their bilinear weights add up per corner, so the
        # sort below sees a run of lookups once
        fx, fy = np.asarray(fx, np.float64), np.asarray(fy, np.float64)
        cell_key = row * WH + np.asarray(i00, np.int64)
        starts = np.flatnonzero(np.concatenate([[True], cell_key[1:] != cell_key[:-1]]))
        corner_w = [np.add.reduceat(J * w, starts)
                    for w in ((1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy)]
        c_row = row[starts]
        c00, c01 = np.asarray(i00, np.int64)[starts], np.asarray(i01, np.int64)[starts]
        keys = np.concatenate([c_row * WH + c for c in (c00, c01, c00 + int(width), c01 + int(width))])
        uniq, inv = _group(keys)
        wsum = np.bincount(inv, weights=np.concatenate(corner_w), minlength=len(uniq))
        keep = wsum != 0.0
        r = uniq[keep] // WH
        counts.append(np.bincount(r, minlength=b - a))
        srcs.append((uniq[keep] % WH).astype(np.uint32))
        weights.append((wsum[keep] / den[r]).astype(np.float32))
    row_start = np.concatenate([[0], np.cumsum(np.concatenate(counts))]).astype(np.uint32)
    return ResamplingOperator(key, row_start, np.concatenate(srcs), np.concatenate(weights),
                              time.perf_counter() - t0)


def _group(keys: np.ndarray) -> tuple:
    """``(unique keys ascending, group of every key)``: ``np.unique`` with ``return_inverse``, by one
    argsort: numpy's stable sort (a timsort for int64), which uses the keys' ascending runs."""
    order = np.argsort(keys, kind="stable")
    s = keys[order]
    start = np.concatenate([[True], s[1:] != s[:-1]])
    inv = np.empty(len(keys), np.int64)
    inv[order] = np.cumsum(start) - 1
    return s[start], inv


def apply_operator(op: ResamplingOperator, env: _envmap.Equirect) -> list:
    """Level 0 of both paraboloids from ``env`` through ``op``: three Float arrays of ``2 R^2`` texels.

    One kernel: a lane per paraboloid texel adds weight times the RGBA-packed source texel (one 16-byte
    gather per entry) over its row: the first entries unrolled, the rest of a long row in a loop
    (:meth:`ResamplingOperator.device`). The sum's order is the row's, so the values do not depend on
    how the row is split."""
    if op.key[1:3] != (env.width, env.height) or op.key[6] != float(env.rotation_deg):
        raise ValueError(f"operator for a {op.key[1]}x{op.key[2]} map at {op.key[6]} deg, not for "
                         f"{env.width}x{env.height} at {env.rotation_deg} deg")
    K, ell_src, ell_w, rem_start, rem_src, rem_w, row = op.device()
    rows = op.rows
    t = dr.arange(UInt32, rows)
    rgba = env.rgba
    acc = dr.zeros(Array4f, rows)
    for j in range(K):  # the first K entries of every row, unrolled, lanes reading neighbouring addresses
        acc = dr.fma(dr.gather(Array4f, rgba, dr.gather(UInt32, ell_src, t + j * rows)),
                     dr.gather(Float, ell_w, t + j * rows), acc)
    end = dr.gather(UInt32, rem_start, t + 1)

    def body(k, acc):  # the rest of the long rows
        w = dr.gather(Float, rem_w, k)
        return k + 1, dr.fma(dr.gather(Array4f, rgba, dr.gather(UInt32, rem_src, k)), w, acc)

    if dr.width(rem_src):
        _, acc = dr.while_loop((dr.gather(UInt32, rem_start, t), acc), lambda k, acc: k < end, body)
    out = dr.zeros(Array4f, rows)
    dr.scatter(out, acc, row)  # lane i computed row row[i]
    dr.eval(out)  # evaluated here: traced into the scatters that pack it, it cost 3x as much
    return [out.x, out.y, out.z]


_MEMORY: dict = {}


def operator_for(width: int, height: int, resolution: int, supersample: int, border: bool = True,
                 rotation_deg: float = 0.0, store=None) -> tuple:
    """``(operator, built)``: the operator of these settings from memory, else from ``store`` (an object with
    ``load(key)`` and ``save(op)``, e.g. on disk beside the GT cache), else built here (``built`` True) and
    handed to ``store``."""
    key = operator_key(width, height, resolution, supersample, border, rotation_deg)
    op = _MEMORY.pop(key, None)
    if op is None and store is not None:
        op = store.load(key)
    built = op is None
    if built:
        op = build_operator(width, height, resolution, supersample, border, rotation_deg)
        if store is not None:
            store.save(op)
    while len(_MEMORY) >= MEMORY_CACHE_SIZE:
        _MEMORY.pop(next(iter(_MEMORY)))
    _MEMORY[key] = op
    return op, built


def entries_per_texel(op: ResamplingOperator) -> float:
    """Mean entries per row: what a frame reads per paraboloid texel."""
    return op.nnz / max(op.rows, 1)
