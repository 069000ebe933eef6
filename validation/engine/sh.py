r"""Order-3 SH irradiance in each engine's convention, each engine's own shader formula, and their files.

decorval computes :math:`E_{lm} = w_l \hat A_l L_{lm}` (``Precomputed.irradiance_sh``): the
irradiance coefficients in RH01's real orthonormal basis, world frame Z up, with the ``sh.window``
of the settings (none by default), so that :math:`E(n) = \sum_{lm} E_{lm} y_{lm}(n)`. Every engine
evaluates the nine polynomials :math:`P = (1, y, z, x, xy, yz, 3z^2-1, xz, x^2-y^2)` of its own
frame's normal (:mod:`.frames`); what it stores in front of them differs:

``gltf`` (``EXT_lights_image_based.irradianceCoefficients``, as Babylon.js, the extension's reference
    consumer, reads them: ``SphericalHarmonics.FromArray``, ``scaleInPlace(intensity)``,
    ``convertIrradianceToLambertianRadiance`` (1/pi) and ``preScaleForRendering``, whose
    ``SH3ylmBasisConstants`` carry the Condon-Shortley sign (-1)^m on m = +-1):
    :math:`c_k = s_k E'_{lm}` with :math:`s = (+,-,+,-,+,-,+,-,+)`, :math:`E'` in the glTF frame.
    The shader evaluates :math:`\frac{1}{\pi}\sum_k c_k s_k K_k P_k = E/\pi`.
``filament`` (``cmgen --sh-shader``, ``sh.txt``; the shader's ``Irradiance_SphericalHarmonics``):
    :math:`c_k = K_k E'_{lm} / \pi`, and the shader evaluates :math:`\max(\sum_k c_k P_k, 0) = E/\pi`.
``unity`` (``SphericalHarmonicsL2``, ``sh[channel, coefficient]``): the same numbers as ``filament``
    in Unity's frame, transposed to ``(3, 9)``. Unity packs them into ``unity_SHAr/g/b``,
    ``unity_SHBr/g/b`` and ``unity_SHC`` as its Entities Graphics package does (``SHProperties``:
    ``(sh[c,3], sh[c,1], sh[c,2], sh[c,0] - sh[c,6])``, ``(sh[c,4], sh[c,5], 3 sh[c,6], sh[c,7])``,
    ``sh[., 8]``) and ``ShadeSH9`` (UnityCG.cginc) evaluates ``dot(SHA, (n, 1)) + dot(SHB, n.xyzz *
    n.yzzx) + SHC (x^2 - y^2)``, which is :math:`\sum_k c_k P_k = E/\pi`. What was verified: that
    packing and formula, from Unity's published sources; that the probe data is premultiplied this
    way is implied by them, and documented by third parties only.
``decorval`` (``decorval sh --json``): :math:`L_{lm}` (with the window: :math:`E_{lm}/\hat A_l`).

Here :math:`K = (0.282095, 0.488603 \times 3, 1.092548 \times 2, 0.315392, 1.092548, 0.546274)` are
RH01's basis constants, :math:`\hat A = (\pi, 2\pi/3, \pi/4)`.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np

from realtime_model.sh_irradiance import A_HAT, SH_INDEX

from ..io.errors import InputError
from ..io.files import json_text, read_input
from . import frames

FORMATS = ("gltf", "filament", "unity", "decorval")
#: The file each format's SH is written to (and recognised by).
FILE_NAMES = {"gltf": "ibl.gltf", "filament": "sh.txt", "unity": "sh_unity.json", "decorval": "sh.json"}
#: The largest SH file read.
MAX_SH_BYTES = 1 << 24
#: The Condon-Shortley signs of Babylon's basis constants, per coefficient.
CS_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
#: :math:`\hat A_l` per coefficient.
A_K = np.array([A_HAT[l] for l, _ in SH_INDEX])
_LABELS = [f"L{l}{m}" for l, m in SH_INDEX]


def polynomials(n: np.ndarray) -> np.ndarray:
    """The nine polynomials ``(1, y, z, x, xy, yz, 3z^2-1, xz, x^2-y^2)`` of unit normals ``(N, 3)``."""
    x, y, z = (np.asarray(n, dtype=np.float64)[:, i] for i in range(3))
    return np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3 * z * z - 1, x * z, x * x - y * y], axis=-1)


#: RH01's basis constants, per coefficient: y_k = K_k P_k (the ratio at any direction where P_k != 0).
K = (frames.basis(np.array([[1.0, 2.0, 3.0]]) / math.sqrt(14.0))
     / polynomials(np.array([[1.0, 2.0, 3.0]]) / math.sqrt(14.0)))[0]


def matrix_to_sh(M: np.ndarray) -> np.ndarray:
    r"""The irradiance coefficients ``(9, 3)`` of RH01's matrix form: :math:`\tilde n^T M \tilde n = \sum E_k y_k(n)`.

    Exact on the unit sphere (no rounding but float64's): with :math:`a = (M_{00}+M_{11})/2`,
    :math:`x^2 + y^2 = 1 - z^2` and :math:`z^2 = (P_6 + 1)/3`, the quadratic form is
    :math:`M_{33} + a + (M_{22}-a)/3 + \frac{M_{22}-a}{3}P_6 + \frac{M_{00}-M_{11}}{2}P_8` plus
    :math:`2M_{13}\,y + 2M_{23}\,z + 2M_{03}\,x + 2M_{01}\,xy + 2M_{12}\,yz + 2M_{02}\,xz`.
    The model evaluates its irradiance through M, so these are what it computes; with RH01's constants in
    full precision (:data:`realtime_model.sh_irradiance.C1`) they equal :math:`\hat A_l L_{lm}` to float64
    rounding."""
    M = np.asarray(M, dtype=np.float64)
    c = np.empty((9, 3))
    a = 0.5 * (M[:, 0, 0] + M[:, 1, 1])
    c[0] = M[:, 3, 3] + a + (M[:, 2, 2] - a) / 3.0
    c[1], c[2], c[3] = 2 * M[:, 1, 3], 2 * M[:, 2, 3], 2 * M[:, 0, 3]
    c[4], c[5], c[7] = 2 * M[:, 0, 1], 2 * M[:, 1, 2], 2 * M[:, 0, 2]
    c[6] = (M[:, 2, 2] - a) / 3.0
    c[8] = 0.5 * (M[:, 0, 0] - M[:, 1, 1])
    return c / K[:, None]


def model_irradiance_sh(pre) -> np.ndarray:
    """The irradiance coefficients the model's shading evaluates (``Precomputed``): from its 4x4 matrices."""
    pre.require("sh")
    if pre.irradiance_matrices is None:
        raise ValueError(f"engine formats hold 3 SH bands; this precomputation has {len(pre.irradiance_sh)} "
                         "coefficients (sh.order must be 3)")
    return matrix_to_sh(pre.irradiance_matrices)


def to_engine(E: np.ndarray, fmt: str) -> np.ndarray:
    """decorval's irradiance coefficients ``E`` ``(9, 3)`` as ``fmt`` stores them (unity: ``(3, 9)``)."""
    E = np.asarray(E, dtype=np.float64)
    if E.shape != (9, 3):
        raise ValueError(f"engine formats hold 3 SH bands (9 x 3 coefficients), got {E.shape}")
    if fmt == "gltf":
        return CS_SIGN[:, None] * frames.to_frame(E, "gltf")
    if fmt == "filament":
        return (K / math.pi)[:, None] * frames.to_frame(E, "filament")
    if fmt == "unity":
        return ((K / math.pi)[:, None] * frames.to_frame(E, "unity")).T
    if fmt == "decorval":
        return E / A_K[:, None]
    raise ValueError(f"SH format {fmt!r}: allowed are {', '.join(FORMATS)}")


def from_engine(c: np.ndarray, fmt: str) -> np.ndarray:
    """The inverse of :func:`to_engine`: decorval's ``E`` ``(9, 3)`` from ``fmt``'s coefficients."""
    c = np.asarray(c, dtype=np.float64)
    if fmt == "gltf":
        return frames.from_frame(CS_SIGN[:, None] * c, "gltf")
    if fmt == "filament":
        return frames.from_frame(c * (math.pi / K)[:, None], "filament")
    if fmt == "unity":
        return frames.from_frame(c.T * (math.pi / K)[:, None], "unity")
    if fmt == "decorval":
        return c * A_K[:, None]
    raise ValueError(f"SH format {fmt!r}: allowed are {', '.join(FORMATS)}")


def irradiance_decorval(L: np.ndarray, n: np.ndarray) -> np.ndarray:
    r""":math:`E(n) = \sum \hat A_l L_{lm} y_{lm}(n)` (RH01 eq. 7), ``(N, 3)``, decorval frame."""
    return frames.basis(n) @ (A_K[:, None] * np.asarray(L, dtype=np.float64))


def irradiance_babylon(c: np.ndarray, n: np.ndarray, intensity: float = 1.0) -> np.ndarray:
    """Irradiance from glTF coefficients as Babylon.js computes it, at glTF-frame normals ``n``.

    ``FromArray``, ``scaleInPlace(intensity)``, ``convertIrradianceToLambertianRadiance`` (1/pi),
    ``preScaleForRendering`` (``SH3ylmBasisConstants`` = s_k K_k); its shader's
    ``computeEnvironmentIrradiance`` is then the sum over the nine polynomials: the Lambertian radiance
    E/pi, times pi here."""
    pre = np.asarray(c, dtype=np.float64) * intensity / math.pi * (CS_SIGN * K)[:, None]
    return math.pi * (polynomials(n) @ pre)


def irradiance_filament(c: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Filament's ``Irradiance_SphericalHarmonics`` (max of the polynomial sum and 0) times pi, ``n`` in its frame."""
    return math.pi * np.maximum(polynomials(n) @ np.asarray(c, dtype=np.float64), 0.0)


def irradiance_unity(sh: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Unity's ``ShadeSH9`` on the ``unity_SH*`` constants packed from ``sh[c, k]``, times pi (Unity frame)."""
    sh = np.asarray(sh, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    out = np.empty((len(n), 3))
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    for c in range(3):
        SHA = np.array([sh[c, 3], sh[c, 1], sh[c, 2], sh[c, 0] - sh[c, 6]])
        SHB = np.array([sh[c, 4], sh[c, 5], sh[c, 6] * 3.0, sh[c, 7]])
        vB = np.stack([x * y, y * z, z * z, z * x], axis=-1)
        out[:, c] = np.stack([x, y, z, np.ones_like(x)], axis=-1) @ SHA + vB @ SHB + sh[c, 8] * (x * x - y * y)
    return math.pi * out


def decorval_document(L: np.ndarray) -> dict:
    """``{"order": 3, "index": [[l, m], ...], "coefficients": [[r, g, b] x 9]}`` (``decorval sh --json``)."""
    return {"order": 3, "index": [list(i) for i in SH_INDEX],
            "coefficients": [[float(v) for v in row] for row in np.asarray(L)]}


def file_text(E: np.ndarray, fmt: str) -> str:
    """The text of ``fmt``'s SH file for irradiance coefficients ``E`` (not for gltf: see :mod:`.gltf`)."""
    c = to_engine(E, fmt)
    if fmt == "filament":  # cmgen's outputSh: fixed, 15 digits, "; // L<l><m>, irradiance, pre-scaled base"
        return "".join(f"({r:.15f}, {g:.15f}, {b:.15f}); // {lab}, irradiance, pre-scaled base\n"
                       for (r, g, b), lab in zip(c, _LABELS))
    if fmt == "unity":
        return json_text({"type": "UnityEngine.Rendering.SphericalHarmonicsL2", "index": "sh[channel, coefficient]",
                          "sh": [[float(v) for v in row] for row in c]}, indent=1) + "\n"
    if fmt == "decorval":
        return json_text(decorval_document(c), indent=1) + "\n"
    raise ValueError(f"no SH text file for format {fmt!r}")


def _numbers(path, key: str, value, shape: tuple) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``, else one line naming the file and the key."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != shape or not np.isfinite(a).all():
        raise InputError(f"{path}: {key}: expected {' x '.join(map(str, shape))} finite numbers "
                         f"(got {'shape ' + 'x'.join(map(str, a.shape)) if a is not None else 'something else'})")
    return a


def _read_filament(path, text: str) -> np.ndarray:
    rows = []
    for i, line in enumerate(ln for ln in text.splitlines() if ln.strip()):
        m = re.fullmatch(r"\s*\(\s*([^,]+),\s*([^,]+),\s*([^)]+)\)\s*;?\s*(//\s*(L\d-?\d)\b.*)?", line)
        if not m:
            raise InputError(f"{path}: line {i + 1}: expected '(r, g, b); // L<l><m>' as cmgen --sh-shader writes")
        if m.group(5) and i < 9 and m.group(5) != _LABELS[i]:
            raise InputError(f"{path}: line {i + 1}: {m.group(5)} where {_LABELS[i]} belongs (order L00, L1-1, L10, "
                             "L11, L2-2, L2-1, L20, L21, L22)")
        rows.append([m.group(k) for k in (1, 2, 3)])
    if len(rows) != 9:
        raise InputError(f"{path}: {len(rows)} coefficient lines; a 3-band SH file (cmgen --sh-shader) has 9")
    try:
        return _numbers(path, "coefficients", [[float(v) for v in r] for r in rows], (9, 3))
    except ValueError:
        raise InputError(f"{path}: a coefficient is not a number") from None


def read_sh(path, fmt: str | None = None) -> tuple[np.ndarray, str]:
    """decorval's ``E`` ``(9, 3)`` from an SH file of any format, and the format it was read as.

    ``fmt`` None: by the file (``.gltf``: glTF; ``.txt``: Filament; JSON with ``sh``: Unity, with
    ``coefficients``: decorval). A glTF light's ``intensity`` scales and its ``rotation`` turns the
    coefficients into the glTF world frame. Anything else: one line, :class:`InputError`."""
    text = read_input(path, "SH coefficients file", MAX_SH_BYTES).decode("utf-8", errors="replace")
    suffix = str(path).lower().rsplit(".", 1)[-1]
    if fmt is None:
        fmt = {"gltf": "gltf", "txt": "filament"}.get(suffix, "json")
    if fmt == "filament":
        return from_engine(_read_filament(path, text), "filament"), "filament"
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno}); SH files are glTF, JSON or "
                         "cmgen's sh.txt") from None
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a JSON object")
    if fmt == "gltf" or (fmt == "json" and "extensions" in doc):
        light = light_of(path, doc)
        c = _numbers(path, "irradianceCoefficients", light.get("irradianceCoefficients"), (9, 3))
        intensity = float(_numbers(path, "intensity", light.get("intensity", 1.0), ()))
        if intensity < 0:
            raise InputError(f"{path}: intensity = {intensity:g}: a brightness multiplier is >= 0")
        R = frames.quaternion_matrix(_numbers(path, "rotation", light.get("rotation", [0, 0, 0, 1]), (4,)))
        world = CS_SIGN[:, None] * (frames.sh_transform(R) @ (CS_SIGN[:, None] * c * intensity))
        return from_engine(world, "gltf"), "gltf"
    if fmt in ("unity", "json") and "sh" in doc:
        return from_engine(_numbers(path, "sh", doc["sh"], (3, 9)), "unity"), "unity"
    if fmt in ("decorval", "json") and "coefficients" in doc:
        if doc.get("order", 3) != 3:
            raise InputError(f"{path}: order {doc.get('order')!r}: engine data holds 3 SH bands")
        return from_engine(_numbers(path, "coefficients", doc["coefficients"], (9, 3)), "decorval"), "decorval"
    raise InputError(f"{path}: no SH coefficients found for format {fmt}: a glTF file with EXT_lights_image_based, "
                     "cmgen's sh.txt, a JSON with 'sh' (Unity, 3 x 9) or 'coefficients' (decorval, 9 x 3)")


def light_of(path, doc: dict) -> dict:
    """The image-based light of a glTF document (the default scene's, else the first); one-line errors."""
    lights = (doc.get("extensions") or {}).get("EXT_lights_image_based", {}).get("lights")
    if not isinstance(lights, list) or not lights or not all(isinstance(x, dict) for x in lights):
        raise InputError(f"{path}: extensions.EXT_lights_image_based.lights: no image-based light in this glTF file")
    scenes = doc.get("scenes") or []
    s = doc.get("scene", 0)
    ref = None
    if isinstance(s, int) and 0 <= s < len(scenes) and isinstance(scenes[s], dict):
        ref = (scenes[s].get("extensions") or {}).get("EXT_lights_image_based", {}).get("light")
    if ref is None:
        return lights[0]
    if not isinstance(ref, int) or not 0 <= ref < len(lights):
        raise InputError(f"{path}: scenes[{s}].extensions.EXT_lights_image_based.light: {ref!r} is not one of the "
                         f"{len(lights)} lights")
    return lights[ref]
