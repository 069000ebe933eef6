r"""Mitsuba BSDF plugin ``decor_ggx``: the real-time model's material, for path-traced GT.

It evaluates :func:`realtime_model.microfacet.brdf` itself -- the very code the
real-time model shades with -- so the two cannot drift apart.

Sampling (a one-sample mixture, so ``pdf`` is the mixture density):

- with probability :math:`p_s` the specular lobe, by visible-normal GGX
  sampling (Heitz 2018), :math:`p(l) = G_1(v)D(h)/(4\cos\theta_v)`;
- otherwise the diffuse lobe, cosine-weighted, :math:`p(l) = \cos\theta_l/\pi`;

with :math:`p_s = w_s/(w_s+w_d)`, :math:`w_s = Y(F(\cos\theta_v))`,
:math:`w_d = (1-m)\,Y(c)` (Y: Rec.709 luminance), clamped to [0.05, 1]
unless a lobe is absent. The returned weight is ``eval / pdf`` exactly.

Naming: Mitsuba's ``si.wi`` points to the viewer (the model's v, ``wo``) and
the sampled ``bs.wo`` to the light (the model's l, ``wi``).

Parameters (Mitsuba properties): ``base_color`` (texture or RGB, default
0.5), ``roughness`` (float or texture, default 0.5), ``metallic`` (float or
texture, default 0), ``normal_map`` (optional texture: the tangent-space
shading normal encoded as (n + 1)/2, see :func:`perturbed_frame`). Both lobes
are always active: the plugin does not honour component selection in the
``BSDFContext`` (no integrator decorval uses asks for it).

With a normal map the model is evaluated in the perturbed frame, and a
direction counts only when it is above the *geometric* surface as well (light
from below the decor is blocked by it; Mitsuba's ``normalmap`` does the same).

References
----------
- Heitz, E. (2018). Sampling the GGX distribution of visible normals. JCGT 7(4).
- Karis, B. (2013). Real shading in Unreal Engine 4.
"""
from __future__ import annotations

import math

import drjit as dr

from .variant import mi

from realtime_model import importance_sampling as _is
from realtime_model import microfacet as _mf
from realtime_model.tone_mapping import REC709_Y

PLUGIN_NAME = "decor_ggx"


def luminance(c):
    """Rec.709 luminance of a drjit colour (the weights of :data:`realtime_model.tone_mapping.REC709_Y`)."""
    return REC709_Y[0] * c.x + REC709_Y[1] * c.y + REC709_Y[2] * c.z


def perturbed_frame(encoded):
    r"""Shading frame ``(s, t, n)`` (in the surface's tangent frame) of a normal map texel.

    :math:`n = \mathrm{normalize}(2e - 1)`, :math:`s = \mathrm{normalize}(\hat x - (n\cdot\hat x)\,n)`
    (the texture's u direction made orthogonal to n), :math:`t = n \times s`. The real-time side
    (:mod:`validation.gt.decor_rt`) shades with the same frame.
    """
    n = dr.normalize(mi.Vector3f(encoded) * 2.0 - 1.0)
    s = dr.normalize(mi.Vector3f(1.0, 0.0, 0.0) - n.x * n)
    return s, dr.cross(n, s), n


def _to(frame, v):
    s, t, n = frame
    return mi.Vector3f(dr.dot(v, s), dr.dot(v, t), dr.dot(v, n))


def _from(frame, v):
    s, t, n = frame
    return s * v.x + t * v.y + n * v.z


def _texture(props, name, default):
    v = props.get(name, default)
    if isinstance(v, mi.Texture):
        return v, None
    return None, float(v)


class DecorGGX(mi.BSDF):
    """Metalness-roughness Cook-Torrance GGX (see module docstring)."""

    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.base_color = props.get("base_color", 0.5)
        if not isinstance(self.base_color, mi.Texture):
            self.base_color = mi.load_dict({"type": "rgb", "value": mi.ScalarColor3f(self.base_color)})
        self.roughness_tex, self.roughness = _texture(props, "roughness", 0.5)
        self.metallic_tex, self.metallic = _texture(props, "metallic", 0.0)
        self.normal_map = props.get("normal_map", None)
        if self.normal_map is not None and not isinstance(self.normal_map, mi.Texture):
            self.normal_map = mi.load_dict({"type": "rgb", "value": mi.ScalarColor3f(self.normal_map)})
        if self.roughness is not None and not 0.0 <= self.roughness <= 1.0:
            raise ValueError("decor_ggx: roughness must lie in [0, 1]")
        if self.metallic is not None and not 0.0 <= self.metallic <= 1.0:
            raise ValueError("decor_ggx: metallic must lie in [0, 1]")
        # a scalar enters the kernels as an opaque input, not a literal: one compiled kernel serves every material
        self._roughness = None if self.roughness is None else dr.opaque(mi.Float, self.roughness)
        self._metallic = None if self.metallic is None else dr.opaque(mi.Float, self.metallic)
        #: a scalar metallic of 1 is a pure metal: its kernel samples the specular lobe only
        self.pure_metal = self.metallic is not None and self.metallic >= 1.0
        self.m_components = [mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide,
                             mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide]
        self.m_flags = self.m_components[0] | self.m_components[1]

    # -- helpers -----------------------------------------------------------
    def _params(self, si, active):
        """(base colour, roughness, metallic, frame or None) at ``si``; scalars as opaque ``Float`` inputs."""
        c = self.base_color.eval(si, active)
        r = self._roughness if self.roughness_tex is None else self.roughness_tex.eval_1(si, active)
        m = self._metallic if self.metallic_tex is None else self.metallic_tex.eval_1(si, active)
        frame = None if self.normal_map is None else perturbed_frame(self.normal_map.eval(si, active))
        return c, r, m, frame

    def _spec_prob(self, c, cos_v, m):
        F0 = _mf.base_color_to_F0(c, m)
        w_s = luminance(_mf.F_Schlick(cos_v, F0))
        w_d = (1.0 - m) * luminance(c)
        if self.pure_metal:
            return dr.full(mi.Float, 1.0, dr.width(cos_v))
        p = dr.clip(w_s / dr.maximum(w_s + w_d, 1e-12), 0.05, 0.95)
        return dr.select(m >= 1.0, 1.0, p)

    def _pdf(self, c, r, m, wi, wo):
        """Mixture pdf of light direction ``wo`` given viewer direction ``wi`` (Mitsuba naming, shading frame)."""
        alpha = _mf.roughness_to_alpha(r)
        p_s = self._spec_prob(c, wi.z, m)
        h = dr.normalize(wi + wo)
        pdf_s = _is.pdf_vndf_l(wi, h, alpha)
        pdf_s = dr.select(dr.dot(wi, h) > 0, pdf_s, 0.0)
        pdf_d = dr.maximum(wo.z, 0.0) * (1.0 / math.pi)
        valid = (wi.z > 0) & (wo.z > 0)
        return dr.select(valid, p_s * pdf_s + (1.0 - p_s) * pdf_d, 0.0)

    def _f_cos(self, c, r, m, wi, wo):
        f = _mf.brdf(wo, wi, c, r, m)
        return mi.Color3f(f) * dr.maximum(wo.z, 0.0)

    def _local(self, si, wo, frame):
        """Viewer and light directions in the shading frame, and the geometric validity of the pair."""
        if frame is None:
            return si.wi, wo, True
        return _to(frame, si.wi), _to(frame, wo), (si.wi.z > 0) & (wo.z > 0)

    # -- Mitsuba interface ---------------------------------------------------
    def sample(self, ctx, si, sample1, sample2, active=True):
        c, r, m, frame = self._params(si, active)
        wi = si.wi if frame is None else _to(frame, si.wi)
        alpha = _mf.roughness_to_alpha(r)
        p_s = self._spec_prob(c, wi.z, m)
        choose_spec = sample1 < p_s
        h = _is.sample_vndf(wi, sample2.x, sample2.y, alpha, vec_type=mi.Vector3f)
        wo_spec = _is.reflect(wi, h)
        wo_diff = mi.warp.square_to_cosine_hemisphere(sample2)
        wo = dr.select(choose_spec, wo_spec, wo_diff)
        bs = mi.BSDFSample3f()
        bs.wo = wo if frame is None else _from(frame, wo)
        bs.pdf = self._pdf(c, r, m, wi, wo)
        bs.eta = 1.0
        bs.sampled_type = mi.UInt32(dr.select(choose_spec, int(mi.BSDFFlags.GlossyReflection),
                                              int(mi.BSDFFlags.DiffuseReflection)))
        bs.sampled_component = dr.select(choose_spec, mi.UInt32(1), mi.UInt32(0))
        valid = active & (wi.z > 0) & (wo.z > 0) & (bs.pdf > 0)
        if frame is not None:
            valid &= (si.wi.z > 0) & (bs.wo.z > 0)
        value = self._f_cos(c, r, m, wi, wo) / dr.maximum(bs.pdf, 1e-20)
        bs.pdf = dr.select(valid, bs.pdf, 0.0)
        return bs, dr.select(valid, value, 0.0)

    def eval(self, ctx, si, wo, active=True):
        c, r, m, frame = self._params(si, active)
        wi_l, wo_l, ok = self._local(si, wo, frame)
        return dr.select(active & ok, self._f_cos(c, r, m, wi_l, wo_l), 0.0)

    def pdf(self, ctx, si, wo, active=True):
        c, r, m, frame = self._params(si, active)
        wi_l, wo_l, ok = self._local(si, wo, frame)
        return dr.select(active & ok, self._pdf(c, r, m, wi_l, wo_l), 0.0)

    def eval_pdf(self, ctx, si, wo, active=True):
        c, r, m, frame = self._params(si, active)
        wi_l, wo_l, ok = self._local(si, wo, frame)
        return (dr.select(active & ok, self._f_cos(c, r, m, wi_l, wo_l), 0.0),
                dr.select(active & ok, self._pdf(c, r, m, wi_l, wo_l), 0.0))

    def traverse(self, callback):
        callback.put("base_color", self.base_color, mi.ParamFlags.Differentiable)

    def to_string(self):
        return (f"DecorGGX[roughness={self.roughness if self.roughness_tex is None else 'texture'}, "
                f"metallic={self.metallic if self.metallic_tex is None else 'texture'}, "
                f"normal_map={'yes' if self.normal_map is not None else 'no'}, base_color={self.base_color}]")


def register() -> None:
    """Register ``decor_ggx`` with Mitsuba (:func:`validation.gt.plugins.register` calls it)."""
    mi.register_bsdf(PLUGIN_NAME, lambda props: DecorGGX(props))
