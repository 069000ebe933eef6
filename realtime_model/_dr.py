"""The drjit array types used throughout :mod:`realtime_model` (AD-capable), on one backend.

``DECORVAL_BACKEND`` (read once, at the first import) picks it:

- ``llvm`` (default): the CPU. These are the same types as Mitsuba's
  ``llvm_ad_rgb`` variant, so the formulas of :mod:`realtime_model.microfacet`
  run unchanged inside the GT BSDF plugin.
- ``cuda``: an NVIDIA GPU (``drjit.cuda.ad``), for ``decorval bench --backend
  cuda``; the GT side stays on the CPU variant and is not used there.

``DECORVAL_LLVM_TARGET`` (read once, likewise) picks the instructions drjit's CPU backend compiles
for: ``native`` (default, this CPU at its widest vectors), ``native-32`` (this CPU's instructions with 32
float32 lanes per kernel variable: two AVX-512 registers, four AVX2 ones, so that each instruction stream has
twice or four times the independent work to hide its gathers' latency behind; on the AVX-512 CPU of
``docs/performance.md`` the forward pass ran 12-14 % faster and the GT 11 %, and LLVM took 1.8x as long to
compile the kernels) or
``x86-64-v3`` (AVX2 and FMA, 8 float32 lanes, which every x86-64 CPU since 2013 runs). A kernel's float32
results depend on its vector width
(its reductions group the lanes by it) and on the instruction set (an AVX-512 reciprocal is another
approximation than an AVX2 one), so two CPUs give the same bits only when both compile for one target:
runs that must be compared to the bit across machines, as the behaviour test's, pin it. The target is set
once, at this module's import, before Mitsuba loads a scene: a scene loaded at one width and rendered after
the width changed gave 22 % of its radiance (measured at 16 then 32 lanes), so nothing changes it later.
"""
import importlib
import os

import numpy as np

from ._backend import BackendError, ensure_llvm

BACKENDS = ("llvm", "cuda")
BACKEND = os.environ.get("DECORVAL_BACKEND", "llvm").strip().lower() or "llvm"
if BACKEND not in BACKENDS:
    raise BackendError(f"DECORVAL_BACKEND={BACKEND!r}: allowed are {', '.join(BACKENDS)}")
if BACKEND == "llvm":
    ensure_llvm()  # must precede the first drjit import
else:
    try:
        ensure_llvm()  # keeps drjit off a libLLVM that aborts, should anything run on the CPU
    except BackendError:
        pass

import drjit as dr  # noqa: E402,F401  (re-exported)

if BACKEND == "cuda" and not dr.has_backend(dr.JitBackend.CUDA):
    raise BackendError("DECORVAL_BACKEND=cuda: drjit finds no CUDA device or driver on this machine; unset it "
                       "(the CPU, llvm, is the default)")

#: In :data:`LLVM_TARGETS`: this CPU's name or features, as libLLVM finds them (what drjit's ``native`` uses).
HOST = "host"
#: Named LLVM targets: (CPU, features, float32 lanes); ``native`` is drjit's own choice for this CPU.
LLVM_TARGETS = {"native": None,
                "native-32": (HOST, HOST, 32),
                "x86-64-v3": ("haswell", "+avx,+avx2,+fma,+f16c,+bmi,+bmi2,+lzcnt,+popcnt,+sse4.2,+movbe", 8)}
LLVM_TARGET = os.environ.get("DECORVAL_LLVM_TARGET", "native").strip().lower() or "native"
if LLVM_TARGET not in LLVM_TARGETS:
    raise BackendError(f"DECORVAL_LLVM_TARGET={LLVM_TARGET!r}: allowed are {', '.join(LLVM_TARGETS)}")

_types = importlib.import_module(f"drjit.{BACKEND}.ad")


def _core(symbol: str, restype=None, argtypes=None):
    """A function of drjit-core's C++ API that drjit's Python module does not expose (by its mangled name)."""
    import ctypes
    from pathlib import Path
    f = getattr(ctypes.CDLL(str(Path(dr.__file__).parent / "libdrjit-core.so")), symbol)
    f.restype, f.argtypes = restype, argtypes
    return f


def _set_llvm_target(cpu: str, features: str, width: int) -> None:
    """drjit-core's ``jit_llvm_set_target``, after the backend's initialisation, which would otherwise replace
    it with the host's."""
    import ctypes
    try:
        set_target = _core("_Z19jit_llvm_set_targetPKcS0_j", None, [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32])
    except (OSError, AttributeError) as e:
        raise BackendError(f"DECORVAL_LLVM_TARGET={LLVM_TARGET}: this drjit has no jit_llvm_set_target ({e}); "
                           "unset it (native is the default)") from None
    set_target(cpu.encode(), features.encode(), width)


def _host_llvm(what: str) -> str:
    """This CPU's ``name`` or ``features`` as the libLLVM drjit loaded finds them (``LLVMGetHostCPUName``,
    ``LLVMGetHostCPUFeatures``): the features of the CPU as it runs, which a virtual machine may have fewer of
    than the CPU's name implies."""
    import ctypes
    path = os.environ.get("DRJIT_LIBLLVM_PATH")
    if not path:
        raise BackendError(f"DECORVAL_LLVM_TARGET={LLVM_TARGET}: no DRJIT_LIBLLVM_PATH to ask for this CPU's "
                           "features; set it to drjit's libLLVM, or unset DECORVAL_LLVM_TARGET (native is the default)")
    lib = ctypes.CDLL(path)
    f = getattr(lib, "LLVMGetHostCPUName" if what == "name" else "LLVMGetHostCPUFeatures")
    f.restype = ctypes.c_void_p
    ptr = f()
    try:
        return ctypes.cast(ptr, ctypes.c_char_p).value.decode()
    finally:
        lib.LLVMDisposeMessage(ctypes.c_void_p(ptr))


def llvm_target() -> tuple:
    """``(CPU, float32 lanes)`` that drjit's CPU backend compiles for now."""
    import ctypes
    cpu = _core("_Z19jit_llvm_target_cpuv", ctypes.c_char_p)
    width = _core("_Z21jit_llvm_vector_widthv", ctypes.c_uint32)
    return cpu().decode(), int(width())


#: The CPU flags (``/proc/cpuinfo``) a named target needs.
_TARGET_FLAGS = {"native": (), "native-32": (), "x86-64-v3": ("avx", "avx2", "fma", "f16c", "bmi1", "bmi2", "abm", "movbe")}


def host_runs_llvm_target(name: str) -> bool:
    """Whether this CPU runs code compiled for the named target of :data:`LLVM_TARGETS`."""
    if not _TARGET_FLAGS[name]:
        return True
    try:
        with open("/proc/cpuinfo") as f:
            have = next((ln.split(":", 1)[1].split() for ln in f if ln.startswith("flags")), [])
    except OSError:
        return False
    return all(x in have for x in _TARGET_FLAGS[name])


if LLVM_TARGETS[LLVM_TARGET] is not None and dr.has_backend(dr.JitBackend.LLVM):
    if not host_runs_llvm_target(LLVM_TARGET):
        raise BackendError(f"DECORVAL_LLVM_TARGET={LLVM_TARGET}: this CPU lacks AVX2/FMA; unset it "
                           "(native is the default)")
    cpu, features, lanes = LLVM_TARGETS[LLVM_TARGET]
    _set_llvm_target(_host_llvm("name") if cpu == HOST else cpu,
                     _host_llvm("features") if features == HOST else features, lanes)
Array2f, Array3f, Array4f, ArrayXf, Bool = _types.Array2f, _types.Array3f, _types.Array4f, _types.ArrayXf, _types.Bool
Float, Float64, TensorXf, UInt32 = _types.Float, _types.Float64, _types.TensorXf, _types.UInt32
Array3f64, UInt64, PCG32 = _types.Array3f64, _types.UInt64, _types.PCG32


def backend_available(name: str) -> bool:
    """Whether drjit can run kernels on backend ``name`` (``llvm`` or ``cuda``) in this process."""
    return bool(dr.has_backend(dr.JitBackend.CUDA if name == "cuda" else dr.JitBackend.LLVM))


def opaque(value):
    """A per-call constant as an opaque kernel input: a number as a ``Float``, three numbers as an ``Array3f``.

    drjit bakes a Python number into the kernel it traces as a literal, so every new value (a view, a
    roughness, an SH coefficient) traces a new kernel and compiles it. An opaque value is a kernel
    parameter instead: one compiled kernel serves every value. Arrays pass through unchanged."""
    if dr.is_array_v(value):
        return value
    if isinstance(value, (int, float)) or getattr(value, "ndim", None) == 0:
        return dr.opaque(Float, float(value))
    return Array3f(*[dr.opaque(Float, float(x)) for x in value])


#: Byte alignment of the numpy memory that :func:`from_numpy` hands to drjit (an AVX-512 vector).
ALIGN = 64
_DTYPES = {dr.VarType.Float32: np.float32, dr.VarType.Float64: np.float64, dr.VarType.UInt32: np.uint32,
           dr.VarType.UInt64: np.uint64, dr.VarType.Int32: np.int32}


def from_numpy(a, T=None):
    """A numpy array as a flat drjit array of type ``T`` (default ``Float``), read from 64-byte aligned memory.

    drjit maps numpy memory into a kernel without copying it, and its LLVM backend records whether the
    pointer is aligned to a full vector (``align 64``) or not (``align 1``) in the kernel's IR. Where numpy's
    allocator puts a small array is left to chance, so the same computation would hash differently from run
    to run and miss drjit's kernel cache. Every numpy array that enters a kernel goes through here (an
    aligned copy where the array is not aligned already)."""
    T = Float if T is None else T
    a = np.ascontiguousarray(a, _DTYPES[dr.type_v(T)]).ravel()
    if a.ctypes.data % ALIGN:
        buf = np.empty(a.size + ALIGN // a.itemsize, a.dtype)
        off = (-buf.ctypes.data % ALIGN) // a.itemsize
        buf[off:off + a.size] = a
        a = buf[off:off + a.size]
    return T(a)


def vec3_from_numpy(a):
    """An ``(n, 3)`` numpy array as an ``Array3f``, each column through :func:`from_numpy`."""
    a = np.asarray(a)
    return Array3f(*(from_numpy(a[:, k]) for k in range(3)))
