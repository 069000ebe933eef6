"""Engine-made precomputation named by a suite, read and checked when the suite is parsed.

Per ``[[envmaps]]``, the map's own data from an engine (in the frame of the map as the suite places
it, i.e. after its ``rotation_deg``, as ``decorval export --rotation-deg`` writes them)::

    sh.coefficients = "engine/sh.txt"   # glTF, Filament (cmgen sh.txt), Unity or decorval SH (validation.engine.sh)
    sh.format = "filament"              # optional: gltf, filament, unity or decorval (default: by the file)
    dp.levels = "engine/dp"             # a folder of level<k>_<upper|lower>.exr (validation.engine.images)

and in ``[settings]``, the LUT (one for the suite)::

    lut.file = "engine/lut.png"         # EXR or 8/16-bit PNG, R = A and G = B
    lut.axes = "roughness_rows"         # or "nov_rows" (rows are n.v)

Paths are relative to the suite file. The run scores them instead of decorval's own
(:mod:`validation.cases.engine_data`), through the same ladder.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..engine import images as _images
from ..engine import sh as _sh
from ..io.errors import InputError
from .checks import beside, shown, string, unknown_keys
from .specs import SuiteError


@dataclass(frozen=True)
class EngineSH:
    """An engine's SH irradiance: its file, the format it was read as, and decorval's ``E`` (9 x 3 tuples)."""

    file: str
    format: str
    E: tuple


@dataclass(frozen=True)
class EngineData:
    """What an env map takes from an engine: SH (or None) and a dual-paraboloid folder (or None)."""

    sh: EngineSH | None = None
    dp_levels: str | None = None


@dataclass(frozen=True)
class EngineLUT:
    """An engine's BRDF LUT file and the way its axes lie (:data:`validation.engine.images.LUT_AXES`)."""

    file: str
    axes: str = "roughness_rows"


def _table(t, f, k: str) -> dict:
    if not isinstance(t, dict):
        raise SuiteError(f"{f}: {k}: expected a table (e.g. {k}.coefficients = \"file\")")
    return t


def load_envmap_engine(e: dict, f, k: str) -> EngineData | None:
    """The ``sh`` and ``dp`` tables of one ``[[envmaps]]`` table (``k`` its prefix), read and checked; or None."""
    sh = dp = None
    if "sh" in e:
        t = _table(e["sh"], f, k + "sh")
        unknown_keys(t, {"coefficients", "format"}, f, k + "sh.")
        if "coefficients" not in t:
            raise SuiteError(f"{f}: {k}sh: needs coefficients = \"file\" (an engine's SH file)")
        fmt = t.get("format")
        if fmt is not None and fmt not in _sh.FORMATS:
            raise SuiteError(f"{f}: {k}sh.format = {shown(fmt)}: allowed: {', '.join(_sh.FORMATS)}")
        path = beside(string(t["coefficients"], f, k + "sh.coefficients"), f)
        try:
            E, read_as = _sh.read_sh(path, fmt)
        except InputError as exc:
            raise SuiteError(f"{f}: {k}sh.coefficients: {exc}") from None
        sh = EngineSH(str(path), read_as, tuple(tuple(float(v) for v in row) for row in E))
    if "dp" in e:
        t = _table(e["dp"], f, k + "dp")
        unknown_keys(t, {"levels"}, f, k + "dp.")
        if "levels" not in t:
            raise SuiteError(f"{f}: {k}dp: needs levels = \"folder\" (an engine's dual-paraboloid levels)")
        folder = beside(string(t["levels"], f, k + "dp.levels"), f)
        try:
            _images.read_dp_levels(folder)
        except InputError as exc:
            raise SuiteError(f"{f}: {k}dp.levels: {exc}") from None
        dp = str(folder)
    return EngineData(sh, dp) if sh is not None or dp is not None else None


def load_engine_lut(settings: dict, f) -> tuple[dict, EngineLUT | None]:
    """``[settings]`` without ``lut.file`` and ``lut.axes``, and the engine LUT they name (read and checked).

    A ``settings`` that is not a table is returned as it is, for :func:`.options.load_settings` to refuse."""
    if not isinstance(settings, dict):
        return settings, None
    lut = settings.get("lut")
    if not isinstance(lut, dict) or ("file" not in lut and "axes" not in lut):
        return settings, None
    rest = {**settings, "lut": {k: v for k, v in lut.items() if k not in ("file", "axes")}}
    if "file" not in lut:
        raise SuiteError(f"{f}: settings.lut.axes needs settings.lut.file (an engine's LUT image)")
    axes = lut.get("axes", "roughness_rows")
    if axes not in _images.LUT_AXES:
        raise SuiteError(f"{f}: settings.lut.axes = {shown(axes)}: allowed: {', '.join(_images.LUT_AXES)}")
    path = beside(string(lut["file"], f, "settings.lut.file"), f)
    try:
        _images.read_lut(path, axes)
    except InputError as exc:
        raise SuiteError(f"{f}: settings.lut.file: {exc}") from None
    return rest, EngineLUT(str(path), axes)
