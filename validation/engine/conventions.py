"""What each exported SH file holds, as written into its ``.convention.json`` sidecar (:mod:`.sh` has the maths)."""
from __future__ import annotations

from . import frames

_ORDER = "L00, L1-1, L10, L11, L2-2, L2-1, L20, L21, L22"
_POLY = "P = (1, y, z, x, x*y, y*z, 3*z*z - 1, x*z, x*x - y*y) of the unit normal in this file's frame"
_K = "K = (0.282095, 0.488603, 0.488603, 0.488603, 1.092548, 1.092548, 0.315392, 1.092548, 0.546274)"

_DOCS = {
    "gltf": {
        "quantity": "irradiance SH coefficients E_lm = A_l L_lm (A = pi, 2pi/3, pi/4), times the light's intensity",
        "where": "extensions.EXT_lights_image_based.lights[0].irradianceCoefficients (9 x [r, g, b])",
        "basis": "real SH with the Condon-Shortley sign, as Babylon.js's SH3ylmBasisConstants: "
                 "c_k = s_k E_k, s = (+, -, +, -, +, -, +, -, +)",
        "frame": "glTF: right-handed, +Y up; n_gltf = (x, z, -y) of decorval's Z-up n",
        "evaluate": f"E(n) = intensity * sum_k c_k s_k K_k P_k(n); {_K}; {_POLY} (Babylon: "
                    "convertIrradianceToLambertianRadiance, preScaleForRendering, computeEnvironmentIrradiance, "
                    "which gives E / pi)",
        "specular": "specularImages: mip k of N for roughness k / (N - 1); RGBD PNG faces +X, -X, +Y, -Y, +Z, -Z "
                    "in OpenGL's cube map layout, divided by intensity; float32 EXR copies in cube/ hold the "
                    "prefiltered radiance itself",
    },
    "filament": {
        "quantity": "pre-scaled irradiance SH for Filament's shader (cmgen --sh-shader): c_k = K_k E_k / pi",
        "basis": f"RH01's real SH (no Condon-Shortley sign), order {_ORDER}",
        "frame": "Filament (glTF's): right-handed, +Y up; n = (x, z, -y) of decorval's Z-up n",
        "evaluate": f"Irradiance_SphericalHarmonics(n) = max(sum_k c_k P_k(n), 0) = E(n) / pi; {_POLY}",
        "text": "one '(r, g, b); // L<l><m>, irradiance, pre-scaled base' line per coefficient, as cmgen writes",
    },
    "unity": {
        "quantity": "UnityEngine.Rendering.SphericalHarmonicsL2 values sh[channel, coefficient] = K_k E_k / pi",
        "basis": f"coefficient order {_ORDER}; the polynomial form that ShadeSH9 evaluates",
        "frame": "Unity: left-handed, +Y up; n_unity = (-x, z, -y) of decorval's Z-up n (glTF's frame with x "
                 "mirrored, as UnityGLTF imports glTF)",
        "evaluate": "unity_SHA = (sh[c,3], sh[c,1], sh[c,2], sh[c,0] - sh[c,6]), unity_SHB = (sh[c,4], sh[c,5], "
                    "3 sh[c,6], sh[c,7]), unity_SHC = sh[., 8]; ShadeSH9(n) = dot(SHA, (n, 1)) + "
                    "dot(SHB, n.xyzz * n.yzzx) + SHC (x*x - y*y) = E(n) / pi",
        "verified": "the packing (Unity's Entities Graphics SHProperties) and ShadeSH9 (UnityCG.cginc) from Unity's "
                    "published sources; that SphericalHarmonicsL2 probe data is premultiplied so is what they imply "
                    "and what third parties document",
    },
    "decorval": {
        "quantity": "radiance SH coefficients L_lm (with the settings' sh.window w_l: w_l L_lm), as decorval sh --json",
        "basis": f"RH01's real orthonormal SH, order {_ORDER}",
        "frame": "decorval: right-handed, Z up",
        "evaluate": "E(n) = sum_lm A_l L_lm y_lm(n), A = (pi, 2pi/3, pi/4) (RH01 eq. 7)",
    },
}


def sh_convention(fmt: str) -> dict:
    """The sidecar document of ``fmt``'s SH file, with its frame matrix (n_engine = M n_decorval)."""
    return {"format": fmt, **_DOCS[fmt], "frame_matrix": frames.FRAMES[fmt].tolist(),
            "units": "W m^-2 (irradiance) from the map's radiance in W m^-2 sr^-1"}
