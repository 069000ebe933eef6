r"""The engines' world frames, and SH coefficients carried from one frame to another.

decorval's world frame is right-handed with +Z up (``docs/conventions.md``). An engine frame is given
by the 3x3 matrix :math:`M` with :math:`n_\text{engine} = M\,n_\text{decorval}`:

- ``gltf`` (glTF 2.0, right-handed, +Y up, +Z front) and ``filament`` (which loads glTF unchanged):
  :math:`(x, y, z) \mapsto (x, z, -y)`, the mapping of Blender's glTF exporter from its own Z-up
  right-handed frame;
- ``unity`` (left-handed, +Y up, +Z forward): the glTF frame with x mirrored, as UnityGLTF imports a
  glTF asset (its ``CoordinateSpaceConversionScale`` (-1, 1, 1)): :math:`(x, y, z) \mapsto (-x, z, -y)`;
- ``decorval``: the identity.

Real SH of band l span a space that every rotation and mirror maps onto itself, so coefficients
:math:`c` in one frame become :math:`c' = T c` in the other with :math:`\sum_k c'_k y_k(M n) =
\sum_k c_k y_k(n)` for every direction n; :func:`sh_transform` finds T by least squares on 64
directions, exact to rounding (the basis functions are polynomials of degree <= 2).
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model.sh_irradiance import sh_basis

FRAMES = {
    "decorval": np.eye(3),
    "gltf": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "filament": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "unity": np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


def fibonacci_directions(n: int) -> np.ndarray:
    """``n`` unit directions spread evenly over the sphere (a Fibonacci lattice), ``(n, 3)`` float64."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (1.0 + math.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def basis(n: np.ndarray, order: int = 3) -> np.ndarray:
    """decorval's real SH basis (RH01) at unit directions ``n`` ``(N, 3)``: ``(N, order^2)`` float64."""
    n = np.asarray(n, dtype=np.float64)
    return np.stack(sh_basis((n[:, 0], n[:, 1], n[:, 2]), order), axis=-1)


def sh_transform(M: np.ndarray, order: int = 3) -> np.ndarray:
    r"""The ``(order^2, order^2)`` matrix T with :math:`\sum_k (Tc)_k y_k(Mn) = \sum_k c_k y_k(n)`.

    ``M`` is orthogonal (a rotation, or a rotation and a mirror)."""
    M = np.asarray(M, dtype=np.float64)
    if M.shape != (3, 3) or not np.allclose(M @ M.T, np.eye(3), atol=1e-9):
        raise ValueError("a frame change is an orthogonal 3x3 matrix")
    n = fibonacci_directions(64)
    B, Bm = basis(n, order), basis(n @ M.T, order)
    T = np.linalg.lstsq(Bm, B, rcond=None)[0]
    T[np.abs(T) < 1e-13] = 0.0  # a signed permutation's T is exact: no rounding dust
    return T


def to_frame(coeffs: np.ndarray, frame: str) -> np.ndarray:
    """decorval-frame SH coefficients ``(9, 3)`` in ``frame``'s (a name of :data:`FRAMES`)."""
    return sh_transform(FRAMES[frame]) @ np.asarray(coeffs, dtype=np.float64)


def from_frame(coeffs: np.ndarray, frame: str) -> np.ndarray:
    """``frame``'s SH coefficients ``(9, 3)`` back in decorval's frame."""
    return sh_transform(FRAMES[frame].T) @ np.asarray(coeffs, dtype=np.float64)


def quaternion_matrix(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion ``[x, y, z, w]`` (glTF's order), normalised first."""
    x, y, z, w = (float(v) for v in q)
    s = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(s) or s < 1e-12:
        raise ValueError("a rotation quaternion needs a finite, non-zero length")
    x, y, z, w = x / s, y / s, z / s, w / s
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
