r"""Diffuse irradiance from 3rd-order spherical harmonics (Ramamoorthi & Hanrahan 2001).

Basis and order (pinned by ``tests/realtime_model/test_sh_irradiance.py``):
the real orthonormal basis of RH01 (eq. 3 with the constants of its
section 2), l <= 2, 9 coefficients per colour channel in the index order

    (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1), (2,0), (2,1), (2,2)

in the world frame (Z up), with

.. math::

    y_{00} = 0.282095, \quad
    (y_{1-1}, y_{10}, y_{11}) = 0.488603\,(y, z, x), \\
    (y_{2-2}, y_{2-1}, y_{21}) = 1.092548\,(xy, yz, xz), \quad
    y_{20} = 0.315392\,(3z^2-1), \quad y_{22} = 0.546274\,(x^2-y^2).

Stages, with the names of the seed pipeline:

1. **SH transform** (:func:`sh_transform`): per texel, the products
   :math:`L(\omega_t)\,y_{lm}(\omega_t)\,\Delta\omega_t`.
2. **SH integrate** (:func:`sh_integrate`): the parallel reduction
   :math:`L_{lm} \approx \sum_t L(\omega_t)\,y_{lm}(\omega_t)\,\Delta\omega_t`
   of :math:`L_{lm} = \int L(\omega)\,y_{lm}(\omega)\,d\omega`, accumulated in
   float64 so that 4096x2048 maps keep full float32 precision.
3. **SH convolve** (:func:`sh_convolve`): :math:`E_{lm} = \hat A_l L_{lm}`
   with :math:`\hat A = (\pi, 2\pi/3, \pi/4)` (RH01 eq. 6-9).
4. **Matrix form** (:func:`irradiance_matrices`, :func:`eval_irradiance_matrix`):
   :math:`E(n) = \tilde n^T M \tilde n`, :math:`\tilde n = (x, y, z, 1)`
   (RH01 eq. 12), one 4x4 matrix per colour channel.

References
----------
- Ramamoorthi, R., Hanrahan, P. (2001). An efficient representation for
  irradiance environment maps. SIGGRAPH 2001. Eq. 3, 6-9, 12.
"""
from __future__ import annotations

import math

import numpy as np

from . import envmap as _envmap
from ._dr import Array3f, ArrayXf, Float, Float64, UInt32, dr, from_numpy, opaque
from .settings import SH_MAX_ORDER, SHSettings

#: Number of SH bands of the seed pipeline (l = 0, 1, 2): the ``sh.order`` default.
SH_ORDER = SHSettings.order
#: Index order of the 9 coefficients of order 3 (for n bands: l = 0..n-1, m = -l..l).
SH_INDEX = ((0, 0), (1, -1), (1, 0), (1, 1), (2, -2), (2, -1), (2, 0), (2, 1), (2, 2))
#: Clamped-cosine convolution weights :math:`\hat A_l` (RH01 eq. 8-9), for l = 0..4:
#: :math:`\hat A_l = 2\pi\frac{(-1)^{l/2-1}}{(l+2)(l-1)}\frac{l!}{2^l ((l/2)!)^2}` for even l >= 2, 0 for odd l > 1.
A_HAT = (math.pi, 2.0 * math.pi / 3.0, math.pi / 4.0, 0.0, -math.pi / 24.0)
_K00 = 0.5 * math.sqrt(1.0 / math.pi)
_K1 = math.sqrt(3.0 / (4.0 * math.pi))
_K2 = math.sqrt(15.0 / (4.0 * math.pi))
_K20 = math.sqrt(5.0 / (16.0 * math.pi))
_K22 = math.sqrt(15.0 / (16.0 * math.pi))
#: RH01 eq. 12 constants, in full precision: :math:`\hat A_l` times the basis constants, c1 = A2 K22,
#: c2 = A1 K1 / 2, c3 = 3 A2 K20, c4 = A0 K00, c5 = A2 K20. RH01 prints them to six digits from rounded
#: basis constants (0.429043, 0.511664, 0.743125, 0.886227, 0.247708; c2 and c3 are 1.2e-6 above the exact
#: values); with those the matrix form would differ from the SH sum :math:`\sum \hat A_l L_{lm} y_{lm}` by
#: up to 1.5e-5 of the irradiance at a room's darkest normal.
C1, C2, C3, C4, C5 = (A_HAT[2] * _K22, A_HAT[1] * _K1 / 2.0, 3.0 * A_HAT[2] * _K20, A_HAT[0] * _K00,
                      A_HAT[2] * _K20)


def sh_index(order: int = SH_ORDER) -> list:
    """(l, m) of each coefficient for ``order`` bands, in storage order."""
    return [(l, m) for l in range(order) for m in range(-l, l + 1)]


def sh_basis(d, order: int = SH_ORDER):
    """The ``order**2`` real SH basis functions at unit direction(s) ``d``, in :func:`sh_index` order.

    Bands 3 and 4 use the Cartesian forms of Sloan (2008), "Stupid spherical
    harmonics tricks", with the same sign convention as RH01's bands 0-2.
    Works for drjit arrays and for numpy arrays (``d`` a tuple ``(x, y, z)``).
    """
    if not 1 <= order <= SH_MAX_ORDER:
        raise ValueError(f"SH order must be 1..{SH_MAX_ORDER}, got {order}")
    x, y, z = d[0], d[1], d[2]
    out = [_K00 + 0.0 * x]
    if order > 1:
        out += [_K1 * y, _K1 * z, _K1 * x]
    if order > 2:
        out += [_K2 * x * y, _K2 * y * z, _K20 * (3.0 * z * z - 1.0), _K2 * x * z, _K22 * (x * x - y * y)]
    if order > 3:
        z2 = z * z
        out += [
            math.sqrt(35 / (32 * math.pi)) * y * (3 * x * x - y * y),
            math.sqrt(105 / (4 * math.pi)) * x * y * z,
            math.sqrt(21 / (32 * math.pi)) * y * (5 * z2 - 1),
            math.sqrt(7 / (16 * math.pi)) * z * (5 * z2 - 3),
            math.sqrt(21 / (32 * math.pi)) * x * (5 * z2 - 1),
            math.sqrt(105 / (16 * math.pi)) * z * (x * x - y * y),
            math.sqrt(35 / (32 * math.pi)) * x * (x * x - 3 * y * y),
        ]
    if order > 4:
        z2 = z * z
        out += [
            0.75 * math.sqrt(35 / math.pi) * x * y * (x * x - y * y),
            0.75 * math.sqrt(35 / (2 * math.pi)) * y * z * (3 * x * x - y * y),
            0.75 * math.sqrt(5 / math.pi) * x * y * (7 * z2 - 1),
            0.75 * math.sqrt(5 / (2 * math.pi)) * y * z * (7 * z2 - 3),
            3 / 16 * math.sqrt(1 / math.pi) * (35 * z2 * z2 - 30 * z2 + 3),
            0.75 * math.sqrt(5 / (2 * math.pi)) * x * z * (7 * z2 - 3),
            3 / 8 * math.sqrt(5 / math.pi) * (x * x - y * y) * (7 * z2 - 1),
            0.75 * math.sqrt(35 / (2 * math.pi)) * x * z * (x * x - 3 * y * y),
            3 / 16 * math.sqrt(35 / math.pi) * (x * x * (x * x - 3 * y * y) - y * y * (3 * x * x - y * y)),
        ]
    return out


def sh_window(order: int, window: str = "none") -> np.ndarray:
    r"""Per-band window :math:`w_l`, l = 0..order-1, against ringing (Sloan 2017).

    ``none``: 1. ``hanning``: :math:`\tfrac12(1 + \cos(\pi l / n))`.
    ``lanczos``: :math:`\operatorname{sinc}(l / n)` with n = ``order``.
    """
    l = np.arange(order, dtype=float)
    if window == "none":
        return np.ones(order)
    if window == "hanning":
        return 0.5 * (1.0 + np.cos(math.pi * l / order))
    if window == "lanczos":
        return np.sinc(l / order)
    raise ValueError(f"SH window must be none, hanning or lanczos, got {window!r}")


def sh_transform(env: _envmap.Equirect, order: int = SH_ORDER):
    r"""SH transform: per-texel products :math:`L\,y_{lm}\,\Delta\omega` (``order**2`` x Array3f).

    Nodes and weights are those of :func:`realtime_model.envmap.texel_directions_and_weights`:
    the texel data points of the shared lookup, whose weights sum to 4 pi.
    """
    d, w = _envmap.texel_directions_and_weights(env.width, env.height, env.rotation_deg)
    L = Array3f(*env.channels)
    Lw = L * w
    return [Lw * y for y in sh_basis(d, order)]


def sh_integrate(products) -> np.ndarray:
    """SH integrate: reduce the products of :func:`sh_transform` to ``(n, 3)`` float64 coefficients.

    Each product is widened to float64 before the reduction so that the sum
    over millions of texels does not lose float32 precision.
    """
    out = np.zeros((len(products), 3))
    for k, p in enumerate(products):
        for c in range(3):
            out[k, c] = np.asarray(dr.sum(Float64(p[c]))).ravel()[0]
    return out


def sh_factors(order: int = SH_ORDER) -> list:
    r"""The azimuthal factor of each basis function: ``(m, kind)`` with kind ``1``, ``cos`` or ``sin``.

    Every real SH function of the basis separates in spherical coordinates about world +Z,
    :math:`y_{lm}(\theta, \phi') = a_{lm}(\theta)\,b_m(\phi')` with :math:`b_0 = 1`,
    :math:`b_m = \cos m\phi'` (m > 0) and :math:`b_{-m} = \sin m\phi'`, where
    :math:`\phi' = \operatorname{atan2}(y, x)` is the world azimuth. Pinned by a test.
    """
    return [(abs(m), "1" if m == 0 else ("cos" if m > 0 else "sin")) for _, m in sh_index(order)]


_SH_TABLES: dict = {}


def _sh_tables(width: int, height: int, rotation_deg: float, order: int):
    """Row and column factors of :func:`sh_project` (float64 maths, float32 storage), the last four kept."""
    key = (int(width), int(height), float(rotation_deg), int(order))
    if key not in _SH_TABLES:
        if len(_SH_TABLES) >= 4:
            _SH_TABLES.pop(next(iter(_SH_TABLES)))
        W, H = key[:2]
        th = np.arange(H) * math.pi / (H - 1)
        edges = np.clip((np.arange(H + 1) - 0.5) * math.pi / (H - 1), 0.0, math.pi)
        band = (np.cos(edges[:-1]) - np.cos(edges[1:])) * (2.0 * math.pi / W)
        facs = sh_factors(order)
        rows = np.zeros((H, len(facs)))
        for k, (m, kind) in enumerate(facs):  # a_k(theta) = y_k at an azimuth where b_k = 1
            ph = math.pi / (2 * m) if kind == "sin" else 0.0
            d = (np.sin(th) * math.cos(ph), np.sin(th) * math.sin(ph), np.cos(th))
            rows[:, k] = sh_basis(d, order)[k] * band
        # world azimuth of column j: the map-frame direction (sin phi, cos phi, 0), phi = 2 pi u, rotated
        phi = 2.0 * math.pi * (np.arange(W) + 0.5) / W
        c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
        az = np.arctan2(s * np.sin(phi) + c * np.cos(phi), c * np.sin(phi) - s * np.cos(phi))
        # through from_numpy: drjit reads numpy memory in place, and where numpy put a small array decided whether
        # the tiles' 8-float reads were one packet or eight gathers, so the kernel hashed differently from run to run
        cols = [from_numpy(f(m * az).astype(np.float32)) for m in range(1, order) for f in (np.cos, np.sin)]
        _SH_TABLES[key] = (from_numpy(rows), cols)
    return _SH_TABLES[key]


#: Rows per lane of :func:`sh_project` (enough lanes for the thread pool at 1024 x 512 and up).
SH_ROWS_PER_LANE = 8


def sh_project(env: _envmap.Equirect, order: int = SH_ORDER) -> np.ndarray:
    r"""SH coefficients :math:`L_{lm}` of the map, ``(order**2, 3)``: transform and integrate fused.

    The same quadrature as ``sh_integrate(sh_transform(env))`` (its reference), over the texel
    nodes :math:`(\theta_i, \phi_j)` with weights :math:`\Delta\omega_i` of
    :func:`realtime_model.envmap.texel_directions_and_weights`. Because each basis function
    separates (:func:`sh_factors`), the double sum factors:

    .. math::

        L_{lm} \approx \sum_i \sum_j L_{ij}\,y_{lm}(\theta_i, \phi_j)\,\Delta\omega_i
               = \sum_i \underbrace{a_{lm}(\theta_i)\,\Delta\omega_i}_{\text{row table}}\;
                 \sum_j L_{ij}\,b_m(\phi_j).

    One pass over the map: each lane takes a tile of ``P`` (up to 8) adjacent texels of a row,
    read as one packet, for :data:`SH_ROWS_PER_LANE` rows. Per row it forms the ``2*order - 1``
    azimuthal sums :math:`\sum_j L_{ij} b_m(\phi_j)` of its tile (per channel) and adds them,
    times the row factors, into ``3 * order**2`` float32 accumulators; the lanes' sums are then
    widened to float64 and summed in lane order, outside the kernel. Each float32 partial sum
    holds at most ``8 P`` texels, so the result is the float64 sum to about 1e-7 relative. (A
    scatter-add of the lanes into the coefficients, in the kernel, summed them in the order
    drjit's threads took its blocks: the last bits changed with the thread count and from run to
    run.)
    """
    W, H = env.width, env.height
    rows, cols = _sh_tables(W, H, env.rotation_deg, order)
    facs = sh_factors(order)
    n = len(facs)
    P = next(p for p in (8, 4, 2, 1) if W % p == 0)
    nt, K = W // P, SH_ROWS_PER_LANE
    lane = dr.arange(UInt32, nt * ((H + K - 1) // K))
    tile = lane % nt
    if P > 1:
        B = [dr.gather(ArrayXf, col, tile, shape=(P, nt)) for col in cols]
    else:
        B = [[dr.gather(Float, col, tile)] for col in cols]
    row = (lane // nt) * K
    end = dr.minimum(row + K, H)
    which = [0 if kind == "1" else 2 * m - 1 + (kind == "sin") for m, kind in facs]

    def body(row, end, *acc):
        acc = list(acc)
        a = [dr.gather(Float, rows, n * row + k) for k in range(n)]
        for c, ch in enumerate(env.channels):
            if P > 1:
                Lp = dr.gather(ArrayXf, ch, row * nt + tile, shape=(P, nt * H))
            else:
                Lp = [dr.gather(Float, ch, row * nt + tile)]
            sums = [Lp[0]]
            for p in range(1, P):
                sums[0] = sums[0] + Lp[p]
            for b in B:
                r = Lp[0] * b[0]
                for p in range(1, P):
                    r = dr.fma(Lp[p], b[p], r)
                sums.append(r)
            for k in range(n):
                acc[3 * k + c] = dr.fma(a[k], sums[which[k]], acc[3 * k + c])
        return (row + 1, end, *acc)

    out = dr.while_loop((row, end, *[Float(0.0) for _ in range(3 * n)]),
                        lambda row, end, *acc: row < end, body)
    acc = out[2:]
    dr.eval(*acc)
    lanes = np.stack([np.asarray(v) for v in acc])  # (3 n, lanes) float32
    return np.add.reduce(lanes, axis=1, dtype=np.float64).reshape(n, 3)  # in a fixed order, in float64


def order_of(coeffs) -> int:
    n = int(round(math.sqrt(len(coeffs))))
    if n * n != len(coeffs):
        raise ValueError(f"{len(coeffs)} SH coefficients is not a square number")
    return n


def sh_convolve(L_lm: np.ndarray, window: str = "none") -> np.ndarray:
    r"""SH convolve with the clamped cosine: :math:`E_{lm} = w_l \hat A_l L_{lm}` (RH01 eq. 6-9).

    ``window`` (default none, as RH01) damps the higher bands against ringing (:func:`sh_window`).
    """
    L_lm = np.asarray(L_lm, dtype=np.float64)
    order = order_of(L_lm)
    w = sh_window(order, window)
    a = np.array([A_HAT[l] * w[l] for l, _ in sh_index(order)])
    return L_lm * a[:, None]


def eval_sh(coeffs: np.ndarray, n) -> Array3f:
    r""":math:`\sum_{lm} c_{lm}\,y_{lm}(n)` for ``(k, 3)`` coefficients; e.g. E(n) from :func:`sh_convolve`.

    The coefficients are opaque kernel inputs (:func:`realtime_model._dr.opaque`): a new capture's SH
    compiles nothing."""
    ys = sh_basis(n, order_of(coeffs))
    out = [0.0, 0.0, 0.0]
    for k, y in enumerate(ys):
        for c in range(3):
            out[c] = out[c] + opaque(float(coeffs[k, c])) * y
    return Array3f(*out)


def irradiance_matrices(L_lm: np.ndarray) -> np.ndarray:
    r"""RH01 eq. 12: one symmetric 4x4 matrix M per colour channel, ``(3, 4, 4)``.

    .. math::

        M = \begin{pmatrix}
        c_1 L_{22} & c_1 L_{2-2} & c_1 L_{21} & c_2 L_{11} \\
        c_1 L_{2-2} & -c_1 L_{22} & c_1 L_{2-1} & c_2 L_{1-1} \\
        c_1 L_{21} & c_1 L_{2-1} & c_3 L_{20} & c_2 L_{10} \\
        c_2 L_{11} & c_2 L_{1-1} & c_2 L_{10} & c_4 L_{00} - c_5 L_{20}
        \end{pmatrix}
    """
    L = np.asarray(L_lm, dtype=np.float64)
    if len(L) != 9:
        raise ValueError(f"the 4x4 matrix form is for order 3 (9 coefficients), got {len(L)}")
    L00, L1m1, L10, L11, L2m2, L2m1, L20, L21, L22 = L
    M = np.zeros((3, 4, 4))
    for c in range(3):
        M[c] = [
            [C1 * L22[c], C1 * L2m2[c], C1 * L21[c], C2 * L11[c]],
            [C1 * L2m2[c], -C1 * L22[c], C1 * L2m1[c], C2 * L1m1[c]],
            [C1 * L21[c], C1 * L2m1[c], C3 * L20[c], C2 * L10[c]],
            [C2 * L11[c], C2 * L1m1[c], C2 * L10[c], C4 * L00[c] - C5 * L20[c]],
        ]
    return M


def eval_irradiance_matrix(M: np.ndarray, n) -> Array3f:
    r"""Irradiance :math:`E(n) = \tilde n^T M \tilde n` per channel (RH01 eq. 12), in W/m^2 units of L.

    All 48 entries are opaque kernel inputs (:func:`realtime_model._dr.opaque`), zeros included, so
    that the kernel is the same for every capture."""
    nt = (n[0], n[1], n[2], 1.0)
    out = []
    for c in range(3):
        acc = 0.0
        for i in range(4):
            row = 0.0
            for j in range(4):
                row = row + opaque(float(M[c, i, j])) * nt[j]
            acc = acc + nt[i] * row
        out.append(acc)
    return Array3f(*out)
