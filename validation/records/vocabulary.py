"""The names results use: ladder steps, what each one adds, the stages, and the metrics of a sweep point.

One definition, read by the cases that compute them (:mod:`validation.cases.ladder`), the analyses
and the report.
"""

#: The approximation ladder, GT first (:mod:`validation.cases.ladder`).
LADDER_STEPS = ("gt", "exact", "sh_diffuse", "dp_filtered", "split_sum", "prefiltered_storage", "lut_storage",
                "ldr_capture")
#: The step only one specular technique has (``specular.method``): the other's is left out of its ladder.
TECHNIQUE_STEPS = {"fis_dp": "dp_filtered", "prefiltered": "prefiltered_storage"}


def ladder_steps_of(method: str) -> tuple:
    """The ladder's steps with ``specular.method = method``, in order (:data:`LADDER_STEPS` without the other
    technique's step)."""
    other = {v for k, v in TECHNIQUE_STEPS.items() if k != method}
    return tuple(s for s in LADDER_STEPS if s not in other)


#: Steps that are approximations of the shader (their shares add up to 100 %); ldr_capture is the camera's.
SHADER_STEPS = ("sh_diffuse", "dp_filtered", "split_sum", "prefiltered_storage", "lut_storage")
#: What the marginal error of each step after GT is caused by (``decorval decompose``).
LADDER_CAUSES = {"exact": "reference vs GT (noise only)", "sh_diffuse": "SH irradiance",
                 "dp_filtered": "filtered importance sampling of the DP mips",
                 "split_sum": "split-sum factorisation (n = v = R)",
                 "prefiltered_storage": "prefiltered chain (its levels, texels and lod mapping)",
                 "lut_storage": "BRDF LUT storage",
                 "ldr_capture": "LDR capture and inverse tone mapping"}
#: Short labels of the steps after GT (the report's tables and plots).
LADDER_LABELS = {"exact": "exact vs GT (noise)", "sh_diffuse": "SH irradiance",
                 "dp_filtered": "filtered IS (DP mips)", "split_sum": "split sum (n = v = R)",
                 "prefiltered_storage": "prefiltered chain",
                 "lut_storage": "LUT storage", "ldr_capture": "LDR capture + inverse TM"}
#: The stages a case can run (``stages.model`` of a case: :data:`realtime_model.pipeline.STAGES` and the LDR
#: capture), and the ladder steps whose marginal error each one is responsible for: the split sum's
#: factorisation is what the LUT stores, so both of its steps are the LUT's.
STAGE_STEPS = {"sh": ("sh_diffuse",), "dual_paraboloid": ("dp_filtered", "prefiltered_storage"),
               "lut": ("split_sum", "lut_storage"),
               "lights": (), "ldr": ("ldr_capture",)}
#: Short labels of the stages (the report).
STAGE_LABELS = {"sh": "SH irradiance", "dual_paraboloid": "dual paraboloid + filtered IS",
                "lut": "split sum + BRDF LUT", "lights": "punctual lights", "ldr": "LDR capture + inverse TM"}
#: Accuracy and cost of one sweep point (:mod:`validation.run.sweep`); ``--target`` names one of them.
SWEEP_METRICS = ("mean_rel_error", "p95_rel_error", "max_rel_error", "display_code_diff", "frame_ms",
                 "shade_ms_per_mpx", "precompute_ms")
#: The departures of the material model from physics that the model defines (``physical.causes``), in words.
MODEL_ERROR_CAUSES = {"diffuse_without_fresnel": "no (1 − F) on the diffuse lobe",
                      "schlick_fresnel": "Schlick's Fresnel instead of the exact one"}
#: The sweep metrics computed over cases (a --target's scope selects them); the others are costs.
CASE_METRICS = ("mean_rel_error", "p95_rel_error", "max_rel_error", "display_code_diff")
