"""What a run cost in drjit kernels: launches, distinct kernels, compilations and the time spent in them.

drjit traces every computation into a kernel and compiles it unless a kernel with the same hash is in its
in-memory or on-disk cache. A value baked into a kernel as a literal (a seed, a view, a roughness) gives
every new value a new kernel; values passed as opaque inputs do not. :class:`KernelCounter` reads drjit's
kernel history (``dr.JitFlag.KernelHistory``) as a run goes, so that ``results.json`` can say how many
distinct kernels a suite needed and how long compiling them took (``kernels``): a count that grows with
the number of cases is a literal that should be an input.

Fields of :meth:`KernelCounter.record` (all per phase, and ``total``):

- ``launches``: JIT kernels launched;
- ``distinct``: distinct kernel hashes among them, what an empty kernel cache compiles;
- ``compiled``: kernels compiled in this run (in neither of drjit's caches);
- ``from_disk``: kernels loaded from drjit's on-disk cache;
- ``codegen_ms``: time generating their IR (paid on every launch, cached or not);
- ``backend_ms``: time in the LLVM (or CUDA) compiler, paid only by ``compiled`` kernels;
- ``unaligned``: launches of kernels that read an input from memory not aligned to a full vector
  (``align 1`` in their IR). Such a kernel's hash depends on where numpy's allocator happened to put an
  array, so it misses drjit's cache in the next run: numpy arrays enter kernels through
  :func:`realtime_model._dr.from_numpy`, and this count should be 0.
"""
from __future__ import annotations

from realtime_model._dr import dr

#: The keys of one phase's record.
FIELDS = ("launches", "distinct", "compiled", "from_disk", "codegen_ms", "backend_ms", "unaligned")


def _unaligned(ir) -> bool:
    """Whether a kernel's LLVM IR (a ``StringIO`` in drjit's history) loads an input with ``align 1``."""
    return ir is not None and ", align 1," in ir.getvalue()


class KernelCounter:
    """Counts drjit's JIT kernels per phase of a run (module docstring); a context manager that turns
    drjit's kernel history on inside it (and back to what it was)."""

    def __init__(self):
        self._hashes: dict = {}
        self._aligned: dict = {}  # hash -> whether its IR reads every input aligned (read once per hash)
        self._counts: dict = {}
        self._phase = "setup"
        self._was = False

    def __enter__(self) -> "KernelCounter":
        self._was = bool(dr.flag(dr.JitFlag.KernelHistory))
        dr.kernel_history_clear()
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        return self

    def __exit__(self, *exc) -> None:
        self.drain()
        dr.set_flag(dr.JitFlag.KernelHistory, self._was)

    def phase(self, name: str) -> None:
        """Count what follows under ``name`` (what came before stays with the previous phase)."""
        self.drain()
        self._phase = name

    def drain(self) -> None:
        """Move drjit's history into the counts (the history holds each kernel's IR: drained often, it stays small)."""
        if not dr.flag(dr.JitFlag.KernelHistory):
            return
        hist = dr.kernel_history([dr.KernelType.JIT])  # returns the history and clears it
        counts = self._counts.setdefault(self._phase, dict.fromkeys(FIELDS, 0))
        hashes = self._hashes.setdefault(self._phase, set())
        for h in hist:
            counts["launches"] += 1
            hashes.add(h.get("hash"))
            disk = bool(h.get("cache_disk"))
            counts["compiled"] += not (h.get("cache_hit") or disk)
            counts["from_disk"] += disk
            counts["codegen_ms"] += float(h.get("codegen_time", 0.0))
            counts["backend_ms"] += float(h.get("backend_time", 0.0))
            key = h.get("hash")
            if key not in self._aligned:  # one kernel, one IR: its text is searched the first time only
                self._aligned[key] = not _unaligned(h.get("ir"))
            counts["unaligned"] += not self._aligned[key]
        counts["distinct"] = len(hashes)

    def export(self) -> dict:
        """What this counter saw, summed over its phases, as plain data for another process's :meth:`merge`
        (a Dask worker's task sends it back with its record)."""
        self.drain()
        counts = dict.fromkeys(FIELDS, 0)
        for v in self._counts.values():
            for k in FIELDS:
                counts[k] += v[k]
        return {"counts": counts, "hashes": sorted(set().union(*self._hashes.values())) if self._hashes else []}

    def merge(self, exported: dict) -> None:
        """Add another process's :meth:`export` to the current phase (its distinct kernels by hash)."""
        self.drain()
        counts = self._counts.setdefault(self._phase, dict.fromkeys(FIELDS, 0))
        hashes = self._hashes.setdefault(self._phase, set())
        for k in FIELDS:
            if k != "distinct":
                counts[k] += exported["counts"][k]
        hashes.update(exported["hashes"])
        counts["distinct"] = len(hashes)

    def record(self) -> dict:
        """``{phase: {FIELDS}, "total": {FIELDS}}``; ``total.distinct`` counts each hash once over all phases."""
        self.drain()
        out = {k: dict(v) for k, v in self._counts.items()}
        total = dict.fromkeys(FIELDS, 0)
        for v in self._counts.values():
            for k in FIELDS:
                total[k] += v[k]
        total["distinct"] = len(set().union(*self._hashes.values())) if self._hashes else 0
        out["total"] = total
        return out
