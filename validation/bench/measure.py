r"""``decorval bench``: the precompute stages and the forward pass, timed like the seed's Table 1.

Per env map size, with the seed's stage names:

- ``SH transform`` (the per-texel products :math:`L\,y_{lm}\,\Delta\omega`, evaluated),
  ``SH integrate`` (their float64 reductions), ``SH transform + integrate, fused`` (the one pass
  the pipeline runs, :func:`realtime_model.sh_irradiance.sh_project`; the seed's column is the sum
  of its two), ``SH convolve`` (:math:`\hat A_l` and RH01's 4x4 matrices), ``dual-paraboloid``
  (level 0 of both paraboloids from the equirect, :func:`realtime_model.dual_paraboloid.build_level0`),
  ``mip generation`` (the rest of the chain from that level 0, packed), ``total`` (the pipeline's
  precompute: fused SH, convolve, the dual-paraboloid chain);
- the forward shading pass, per million shaded pixels at the stated sample count;
- the ``dp.supersample`` trade: the total at 1, 2 and 4 lookups per texel side, beside the error
  each leaves in the dual-paraboloid levels of a captured map;
- the specular techniques side by side (``specular.method``, :data:`TECHNIQUES`): per size, each one's
  per-frame precompute (the pipeline's total, with the prefilter of the ``prefiltered`` chain in the dual
  paraboloid and in a cube), and at the size nearest 2048 x 1024 the forward pass of each.

Every stage is synchronised (drjit is lazy: each timed call evaluates its outputs with ``dr.eval``
and waits with ``dr.sync_thread``), the first call is timed apart as warm-up (it includes JIT
compilation), then ``repeats`` calls give the median and the spread (min, max).

Baselines on the same input, so that the figures compare across machines:

- ``numpy``: the same stages in vectorised float64 numpy (SH by the texel quadrature,
  :func:`validation.reference.quadrature.sh_float64`; the dual-paraboloid chain,
  :func:`validation.reference.quadrature.dual_paraboloid_float64`);
- ``floor``: the streaming floor, the faster of two single drjit passes that read the map's three
  channels once (:func:`floor_ms`) -- a bound from below on any SH transform.

Growth: time against the map's texel count and against the sample count, with the fitted exponent
of ``time ~ size^k`` (1 is linear; above 1.15 is flagged super-linear).

``--backend cuda`` runs the same in a process whose real-time model is on drjit's CUDA backend
(``DECORVAL_BACKEND=cuda``, :mod:`realtime_model._dr`); without a CUDA device it is refused.
"""
from __future__ import annotations

import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from realtime_model import dp_resampling as _dpr
from realtime_model import dual_paraboloid as _dp
from realtime_model import envmap as _envmap
from realtime_model import pipeline as _pipe
from realtime_model import sh_irradiance as _sh
from realtime_model._dr import Array3f, ArrayXf, Float, UInt32, dr, from_numpy

from ..io.errors import InputError, shown
from ..records.bench import BENCH_SCHEMA, SEED_FORWARD_4K_MS, SEED_SIZES, SEED_TABLE_1, STAGES
from ..records.provenance import versions


#: The tallest map the bench makes (8192 x 4096 RGB float32 is 400 MB, and each stage holds a few copies).
MAX_BENCH_HEIGHT = 4096


def parse_sizes(text: str) -> list:
    out = []
    for item in text.split(","):
        try:
            w, h = (int(x) for x in item.lower().split("x"))
        except ValueError:
            raise InputError(f"--sizes {shown(text)}: expected WxH[,WxH...], e.g. 1024x512,2048x1024") from None
        if w != 2 * h or not 4 <= h <= MAX_BENCH_HEIGHT:
            raise InputError(f"--sizes {shown(item)}: an equirect map is W x H with W = 2H and 4 <= H <= "
                             f"{MAX_BENCH_HEIGHT}")
        out.append((w, h))
    return out


def _map(w: int, h: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.lognormal(0.0, 1.5, size=(h, w, 3)).astype(np.float32)


def _time(fn, repeats: int) -> dict:
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    med = statistics.median(ts)
    return {"median_ms": 1e3 * med, "min_ms": 1e3 * min(ts), "max_ms": 1e3 * max(ts), "repeats": repeats,
            "first_ms": 1e3 * first, "jit_ms": max(1e3 * (first - med), 0.0)}


def _sync(*xs):
    dr.eval(*xs)
    dr.sync_thread()


def drjit_stages(rgb: np.ndarray, settings, repeats: int) -> tuple:
    """``(stages, dp_operator)``: each stage timed per frame, and the resampling operator of level 0 (its
    build once, its entries, and the lookups it replaces timed per frame)."""
    env = _envmap.Equirect.from_array(rgb)
    sh, dps = settings.sh, settings.dp
    state = {}

    def transform():
        state["p"] = _sh.sh_transform(env, sh.order)
        _sync(state["p"])

    def integrate():
        state["L"] = _sh.sh_integrate(state["p"])

    def fused():
        state["L"] = _sh.sh_project(env, sh.order)

    def convolve():
        state["E"] = _sh.sh_convolve(state["L"], sh.window)
        if sh.order == 3:
            state["M"] = _sh.irradiance_matrices(state["L"])

    key = (env.width, env.height, dps.resolution, dps.supersample, dps.border, 0.0)
    t0 = time.perf_counter()  # what a new capture size costs, once; kept in memory for the total below
    op, built = _dpr.operator_for(*key)
    if not built:  # made earlier in this process: make it again, only to time it
        t0 = time.perf_counter()
        _dpr.build_operator(*key)
    build_ms = 1000.0 * (time.perf_counter() - t0)

    def dp_level0():  # per frame: the precomputed operator applied to the map
        level = _dpr.apply_operator(op, env)
        state["dp0"] = (level, _dp.pack_level0(level, dps.resolution, dps.mip_levels or None))
        _sync(*state["dp0"])

    def dp_lookups():  # its reference: every lookup made again
        _sync(*_dp.build_level0(env, dps.resolution, dps.supersample, dps.border, dps.mip_levels or None))

    def mips():
        state["dp"] = _dp.build_mips(*state["dp0"], dps.resolution, dps.mip_levels or None, dps.mip_filter)
        _sync(state["dp"].rgba)

    def total():
        pre = _pipe.precompute(env, settings, lut=np.zeros((2, 2, 2), np.float32))
        _sync(pre.dp.rgba)

    out = {"SH transform": _time(transform, repeats), "SH integrate": _time(integrate, repeats),
           "SH transform + integrate, fused": _time(fused, repeats),
           "SH convolve": _time(convolve, repeats), "dual-paraboloid": _time(dp_level0, repeats),
           "mip generation": _time(mips, repeats)}
    out["total"] = _time(total, repeats)
    operator = {"build_ms": build_ms, "entries": op.nnz,
                "entries_per_texel": _dpr.entries_per_texel(op), "lookups_per_texel": dps.supersample ** 2,
                "by_lookups": _time(dp_lookups, repeats)}
    return out, operator


def floor_ms(rgb: np.ndarray, repeats: int) -> dict:
    """The streaming floor: the fastest of two single passes that read every texel of the three channels.

    ``sum``: ``dr.sum`` of the channels' sum (drjit evaluates the sum into memory, then reduces it);
    ``packets``: each lane reads 8 adjacent texels of each channel as one packet and adds them in
    registers, then one reduction of the lanes (no intermediate array). The floor is the faster one.
    """
    H, W = rgb.shape[:2]
    chans = tuple(from_numpy(rgb[..., c]) for c in range(3))
    dr.eval(*chans)
    P = next(p for p in (8, 4, 2, 1) if (W * H) % p == 0)

    def by_sum():
        _sync(dr.sum(chans[0] + chans[1] + chans[2]))

    def by_packets():
        i = dr.arange(UInt32, W * H // P)
        acc = Float(0.0)
        for ch in chans:
            v = dr.gather(ArrayXf, ch, i, shape=(P, W * H // P)) if P > 1 else [dr.gather(Float, ch, i)]
            for k in range(P):
                acc = acc + v[k]
        _sync(dr.sum(acc))
    ways = {"sum": _time(by_sum, repeats), "packets": _time(by_packets, repeats)}
    best = min(ways, key=lambda k: ways[k]["median_ms"])
    return dict(ways[best], method=best, methods={k: v["median_ms"] for k, v in ways.items()})


def numpy_stages(rgb: np.ndarray, settings, repeats: int) -> dict:
    from ..reference.quadrature import dual_paraboloid_float64, sh_float64
    dps = settings.dp
    rgb64 = rgb.astype(np.float64)
    state = {}

    def sh():
        state["L"] = sh_float64(rgb64)

    def dp_all():
        state["dp"] = dual_paraboloid_float64(rgb64, dps.resolution, dps.supersample, 0.0, dps.mip_filter)
    t_sh = _time(sh, repeats)
    t_dp = _time(dp_all, repeats)
    return {"SH transform + integrate": t_sh, "dual-paraboloid + mips": t_dp,
            "total": {k: (t_sh[k] + t_dp[k] if k.endswith("_ms") else t_sh[k]) for k in t_sh}}


def _forward_views(pixels: int) -> Array3f:
    """``pixels`` random view directions above the plane (the forward pass's input)."""
    rng = np.random.default_rng(1)
    z = 0.05 + 0.95 * rng.random(pixels)
    ph = 2 * math.pi * rng.random(pixels)
    r = np.sqrt(1 - z * z)
    return Array3f(from_numpy(r * np.cos(ph)), from_numpy(r * np.sin(ph)), from_numpy(z))


def forward_ms_per_mpx(rgb: np.ndarray, settings, samples_list, repeats: int, pixels: int = 1 << 16) -> dict:
    """The forward pass of ``fis_dp`` per million pixels at each of ``samples_list`` samples."""
    settings = settings.with_overrides({"specular.method": "fis_dp"})
    env = _envmap.Equirect.from_array(rgb)
    pre = _pipe.precompute(env, settings)
    wo = _forward_views(pixels)
    mat = _pipe.Material("bench", (0.45, 0.30, 0.18), 0.45, 0.0)
    out = {}
    for n in samples_list:
        p2 = _pipe.Precomputed(pre.env, pre.sh_coeffs, pre.irradiance_sh, pre.irradiance_matrices, pre.dp, pre.lut,
                               settings.with_overrides({"specular.samples": int(n)}))

        def one():
            _sync(_pipe.shade_plane(p2, mat, wo))
        t = _time(one, repeats)
        out[str(n)] = {k: (v * (1_000_000 / pixels) if k.endswith("_ms") else v) for k, v in t.items()}
    return out


#: Captured map of the accuracy column of the ``dp.supersample`` trade (the brightest small lamps of the six).
TRADE_MAP = Path(__file__).resolve().parents[2] / "scenes" / "envmaps" / "interior.exr"
TRADE_SUPERSAMPLES = (1, 2, 4, 8, 16)
TRADE_REFERENCE = 32


def dp_level_errors(levels, ref, which=(0, 2, 4)) -> dict:
    """Solid-angle-weighted RMS difference of dual-paraboloid levels, relative to the reference's mean."""
    out = {}
    for k in which:
        if k >= len(ref):
            continue
        w = _dp.texel_solid_angles(ref[k].shape[1])[None, ..., None]
        mean = float((ref[k] * w).sum() / w.sum() / 3)
        rms = math.sqrt(float(((levels[k] - ref[k]) ** 2 * w).sum() / w.sum() / 3))
        out[str(k)] = rms / mean
    return out


def supersample_trade(rgb: np.ndarray, settings, repeats: int) -> dict:
    """The precompute total at each ``dp.supersample``, beside what it costs in accuracy.

    Time: the whole precompute on the bench map. Accuracy: on a captured map (:data:`TRADE_MAP`,
    whose lamps are a few texels of up to 25,000x the sensor's white), each level's RMS difference
    from a ``32 x 32``-lookup build, relative to the level's mean: a lookup grid too coarse for
    such lamps hits or misses them, and the coarser levels inherit it.
    """
    env = _envmap.Equirect.from_array(rgb)
    lut = np.zeros((2, 2, 2), np.float32)
    acc_env = None
    if TRADE_MAP.exists():
        from ..io.exr import read_envmap
        acc_env = _envmap.Equirect.from_array(read_envmap(TRADE_MAP))
        R = settings.dp.resolution
        ref = _dp.build(acc_env, R, None, TRADE_REFERENCE, settings.dp.border, settings.dp.mip_filter).level_arrays
    out = {"map": TRADE_MAP.name if acc_env is not None else None, "reference_supersample": TRADE_REFERENCE,
           "default": settings.dp.supersample, "rows": {}}
    for sub in sorted(set(TRADE_SUPERSAMPLES) | {settings.dp.supersample}):
        st = settings.with_overrides({"dp.supersample": sub})

        def total():
            _sync(_pipe.precompute(env, st, lut=lut).dp.rgba)
        row = {"total": _time(total, repeats)}
        if acc_env is not None:
            lv = _dp.build(acc_env, st.dp.resolution, None, sub, st.dp.border, st.dp.mip_filter).level_arrays
            row["level_rms_error"] = dp_level_errors(lv, ref)
        out["rows"][str(sub)] = row
    return out


#: The specular techniques the bench sets side by side: name -> the settings that select it.
TECHNIQUES = {"fis_dp": {"specular.method": "fis_dp"},
              "prefiltered (dp)": {"specular.method": "prefiltered", "specular.storage": "dp"},
              "prefiltered (cube)": {"specular.method": "prefiltered", "specular.storage": "cube"}}


def technique_costs(rgb: np.ndarray, settings, repeats: int, forward: bool = False, pixels: int = 1 << 16) -> dict:
    """Per technique of :data:`TECHNIQUES` (with ``settings``' other knobs): the per-frame precompute (``total``,
    and ``prefilter``, the chain's part of it) and, if ``forward``, the forward pass per million pixels."""
    env = _envmap.Equirect.from_array(rgb)
    lut = np.zeros((2, 2, 2), np.float32)
    mat = _pipe.Material("bench", (0.45, 0.30, 0.18), 0.45, 0.0)
    shade_lut = _pipe.build_lut(settings)  # the techniques share it (no specular.* knob changes it)
    out = {}
    for name, over in TECHNIQUES.items():
        st = settings.with_overrides(over)

        def total():
            pre = _pipe.precompute(env, st, lut=lut)
            _sync(pre.dp.rgba, *([pre.prefiltered.texture.rgba] if pre.prefiltered is not None else []))
        row = {"total": _time(total, repeats)}
        pre = _pipe.precompute(env, st, lut=shade_lut)
        if pre.prefiltered is not None:
            row["prefilter"] = _time(lambda: _sync(_pipe.prefilter(pre.dp, st).texture.rgba), repeats)
            row["texels"] = pre.prefiltered.texels
        if forward:
            wo = _forward_views(pixels)
            t = _time(lambda: _sync(_pipe.shade_plane(pre, mat, wo)), repeats)
            row["forward_ms_per_mpx"] = {k: (v * (1_000_000 / pixels) if k.endswith("_ms") else v) for k, v in t.items()}
        out[name] = row
    return out


def growth_exponent(xs, ys) -> float:
    """k of ys ~ xs^k by least squares in log-log; NaN with fewer than two points or a time of 0."""
    if len(xs) < 2 or min(ys) <= 0:
        return float("nan")
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def device_name(backend: str = "llvm") -> str:
    if backend == "cuda":
        import subprocess
        try:
            out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                                 text=True, timeout=20).stdout.strip().splitlines()
            return out[0] if out else "CUDA device"
        except (OSError, subprocess.SubprocessError):
            return "CUDA device"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _nearest_2048(sizes) -> tuple:
    """The size nearest 2048 x 1024 (the forward pass's and the trade's)."""
    return sizes[min(range(len(sizes)), key=lambda i: abs(sizes[i][0] - 2048))]


def run_bench(sizes, backend: str, repeats: int = 7, samples=(8, 32, 128), settings=None, progress=None) -> dict:
    import os

    from realtime_model import _dr
    if backend != _dr.BACKEND:
        raise InputError(f"--backend {backend}: this process runs the real-time model on {_dr.BACKEND} "
                         f"(DECORVAL_BACKEND); 'decorval bench --backend {backend}' starts one on {backend}")
    settings = settings or _pipe.RealtimeSettings()
    data = {"schema_version": BENCH_SCHEMA, "backend": backend, "device": device_name(backend),
            "threads": os.cpu_count(), "versions": versions(),
            "settings": settings.as_dict(), "repeats": repeats, "sizes": {}, "seed_table_1": {
                "device": "NVIDIA RTX 2070 Super", "sizes": list(SEED_SIZES), "stages_ms": SEED_TABLE_1,
                "forward_4k_ms": SEED_FORWARD_4K_MS}}
    for (w, h) in sizes:
        rgb = _map(w, h)
        key = f"{w}x{h}"
        if progress is not None:
            print(f"[bench] {key}", file=progress, flush=True)
        st, operator = drjit_stages(rgb, settings, repeats)
        npy = numpy_stages(rgb, settings, max(1, min(repeats, 3)))
        fl = floor_ms(rgb, repeats)
        tot = st["total"]["median_ms"]
        data["sizes"][key] = {
            "texels": w * h, "stages": st, "dp_operator": operator, "numpy": npy, "floor": fl,
            "techniques": technique_costs(rgb, settings, repeats, forward=(w, h) == _nearest_2048(sizes)),
            "ratios": {"total_over_floor": tot / fl["median_ms"] if fl["median_ms"] > 0 else None,
                       "numpy_over_total": npy["total"]["median_ms"] / tot if tot > 0 else None}}
    w0, h0 = _nearest_2048(sizes)
    # the trade before the forward pass, whose large arrays would otherwise share the caches with it
    data["supersample_trade"] = dict(supersample_trade(_map(w0, h0), settings, repeats), size=f"{w0}x{h0}")
    data["forward"] = {"size": f"{w0}x{h0}", "ms_per_mpx": forward_ms_per_mpx(_map(w0, h0), settings, samples, repeats)}
    xs = [data["sizes"][k]["texels"] for k in data["sizes"]]
    data["growth"] = {s: growth_exponent(xs, [data["sizes"][k]["stages"][s]["median_ms"] for k in data["sizes"]])
                      for s in STAGES}
    ns = [int(n) for n in data["forward"]["ms_per_mpx"]]
    data["growth"]["forward vs samples"] = growth_exponent(ns, [data["forward"]["ms_per_mpx"][str(n)]["median_ms"]
                                                                for n in ns])
    data["super_linear"] = [k for k, v in data["growth"].items() if v == v and v > 1.15]
    return data
