r"""Image cases: what the person at the table sees, rendered by GT and by the real-time shader.

An image case is a decor (:func:`validation.cases.decor.decor_maps`) covering the table's display, an
environment (map and lights) and a named view (:mod:`validation.cases.views`: the tracked eye and the
flashlight). Its scene and both renders are :mod:`validation.gt.image_scene`; its metrics
:func:`validation.analysis.image_metrics.image_metrics`. ``physical.model_error`` scores the model's
GT image against the physical counterpart, ``physical.total_error`` the real-time image.

Per-pixel GT noise inflates every metric but the signed mean and the excess
relMSE. So each image case also renders a second, independent GT and records
the metrics of GT against GT (``noise_floor``): an error metric is meaningful
where it stands clear of its noise floor (which holds twice the GT variance).

Beside the EXRs of GT, real-time image, GT noise and physical GT, each case writes the PNGs the report
shows (display-encoded GT and real-time image, false-colour error), so that a report needs only the
results directory.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from realtime_model.off_axis import Screen
from realtime_model.tone_mapping import display_encode, luminance

from ..analysis.image_metrics import image_metrics
from ..config import EnvmapSpec
from ..gt.image_scene import ImageRender, render_gt_cached, render_rt
from ..gt.scene import case_seed
from ..io.files import safe_stem
from ..io.exr import write_exr_rgb
from ..io.maps import DecorMaps
from ..io.png import png_bytes
from ..records.image import ImageRecord
from .views import View


@dataclass(frozen=True)
class ImageCase:
    decor: DecorMaps
    envmap: EnvmapSpec
    view: View

    @property
    def key(self) -> tuple:
        return (self.decor.name, self.envmap.name, self.view.name)

    @property
    def lights(self) -> tuple:
        """The env map's lights and the view's flashlight."""
        return tuple(self.envmap.lights) + ((self.view.light,) if self.view.light is not None else ())

    def render(self, screen: Screen, width_px: int, spp: int, seed: int, conductor: str | None = None) -> ImageRender:
        """The plain description of its GT render (:class:`validation.gt.image_scene.ImageRender`)."""
        e = self.envmap
        return ImageRender(self.decor, str(e.file), e.rotation_deg, self.lights, tuple(self.view.eye), screen,
                           int(width_px), int(spp), int(seed), False, conductor, e.clamp_bad_pixels, e.ldr)


def display_png(rgb: np.ndarray, exposure: float, display) -> bytes:
    """8-bit sRGB PNG of a radiance image at display exposure ``exposure`` (the env map's,
    :func:`validation.cases.angle.display_exposure_of`), tone mapped as the suite's ``display`` settings say
    (:class:`realtime_model.settings.DisplaySettings`: the operator and its white), as the angle cases' code
    values are."""
    return png_bytes(np.round(255.0 * display_encode(rgb, exposure, display.operator, display.white)).astype(np.uint8))


def envmap_thumbnail_png(rgb: np.ndarray, exposure: float, display, width: int = 256) -> bytes:
    """A thumbnail of an env map: box-filtered to about ``width`` texels across (the mean radiance of each
    block, so the map's own display exposure ``exposure`` still applies), then :func:`display_png`."""
    H, W, _ = rgb.shape
    f = max(W // width, 1)
    small = np.asarray(rgb, np.float64)[: H - H % f, : W - W % f].reshape(H // f, f, W // f, f, 3).mean(axis=(1, 3))
    return display_png(small, exposure, display)


def error_png(gt: np.ndarray, rt: np.ndarray, gt_se: np.ndarray | None = None) -> bytes:
    """False colour of the signed relative luminance error on the report's error scale
    (:mod:`validation.analysis.error_scale`: log magnitude, orange above the GT, purple below), grey where
    the difference is within :data:`validation.analysis.scoring.Z_RESOLVED` of the GT's per-pixel standard errors
    ``gt_se`` (luminance), so noise does not look like error."""
    from ..analysis.error_scale import error_rgb
    from ..analysis.scoring import Z_RESOLVED
    y_gt, y_rt = luminance(gt), luminance(rt)
    rel = (y_rt - y_gt) / np.maximum(y_gt, 1e-12)
    within = None if gt_se is None else np.abs(y_rt - y_gt) <= Z_RESOLVED * np.asarray(gt_se)
    return png_bytes(np.round(error_rgb(rel, within)).astype(np.uint8))


def suite_image_cases(suite) -> list:
    """A suite's image cases (decor x envmap x view), envmap-major, each with its decor's spec."""
    from .decor import decor_maps
    from .views import named_views
    im = suite.images
    views = {**named_views(), **{v.name: View(v.name, v.eye, v.light) for v in im.custom_views}}
    maps = {d.name: decor_maps(d) for d in im.decors}
    return [(ImageCase(maps[d.name], e, views[v]), d) for e in im.envmaps for d in im.decors for v in im.views]


def image_seed(suite, case: ImageCase) -> int:
    """The GT seed of an image case of ``suite`` (:meth:`validation.config.specs.Suite.seed_key`)."""
    return case_seed("image", *suite.seed_key(*case.key))


def _write(out_dir: Path, stem: str, gt, rt, gt_se, exposure: float, display) -> dict:
    """The case's EXRs and PNGs under ``out_dir/images``; their paths relative to ``out_dir``."""
    d = Path(out_dir) / "images"
    d.mkdir(parents=True, exist_ok=True)
    files = {}
    for tag, arr in (("gt", gt), ("rt", rt), ("gt_stderr", np.repeat(gt_se[..., None], 3, -1))):
        p = d / f"{stem}_{tag}.exr"
        write_exr_rgb(p, arr)
        files[tag] = str(p.relative_to(out_dir))
    for tag, png in (("gt_png", display_png(gt, exposure, display)), ("rt_png", display_png(rt, exposure, display)),
                     ("error_png", error_png(gt, rt, gt_se))):
        p = d / f"{stem}_{tag[:-4]}.png"
        p.write_bytes(png)
        files[tag] = str(p.relative_to(out_dir))
    return files


def run_image_case(case: ImageCase, screen: Screen, width_px: int, spp: int, seed: int, pre, exposure: float,
                   display, out_dir: Path, cache=None, physical: bool = False, conductor: str | None = None) -> dict:
    """Render both sides, score them, write ``images/<decor>__<env>__<view>_{gt,rt,gt_stderr}.exr`` (and PNGs,
    tone mapped by the ``display`` settings); the case's results table
    (:class:`validation.records.image.ImageRecord`'s JSON)."""
    t0 = time.perf_counter()
    req = case.render(screen, width_px, spp, seed, conductor)
    g1, cached = render_gt_cached(cache, req)
    g2, _ = render_gt_cached(cache, req.with_seed(case_seed("image-noise-floor", seed)))
    gt, gt_se = g1["gt"], g1["gt_stderr"]
    t1 = time.perf_counter()
    rt = render_rt(req, pre)
    t2 = time.perf_counter()
    if not (np.all(np.isfinite(gt)) and np.all(np.isfinite(rt))):
        raise FloatingPointError(f"image case {case.key}: non-finite pixels")
    stem = safe_stem("__".join(case.key))
    files = _write(out_dir, stem, gt, rt, gt_se, exposure, display)
    H, W = gt.shape[:2]
    phys = None
    if physical:
        pg = render_gt_cached(cache, req.as_physical())[0]
        p = Path(out_dir) / "images" / f"{stem}_physical.exr"
        write_exr_rgb(p, pg["gt"])
        files["physical"] = str(p.relative_to(out_dir))
        phys = {"bsdf": "principled + roughconductor" if case.decor.metallic.max() > 0 else "principled",
                "conductor": conductor,
                "model_error": image_metrics(pg["gt"], gt, np.hypot(pg["gt_stderr"], gt_se), exposure),
                "total_error": image_metrics(pg["gt"], rt, pg["gt_stderr"], exposure)}
    light = case.view.light
    return ImageRecord(
        case.decor.name, case.envmap.name, case.view.name, tuple(case.view.eye), None if light is None else {
            "position": list(light.position), "target": list(light.target), "intensity": list(light.intensity),
            "cutoff_angle": light.cutoff_angle, "beam_width": light.beam_width},
        W, H, int(spp), int(seed), float(exposure), t1 - t0, t2 - t1, cached, image_metrics(gt, rt, gt_se, exposure),
        image_metrics(gt, g2["gt"], np.hypot(gt_se, g2["gt_stderr"]), exposure), phys, files,
        image_stages(case, req, pre)).to_json()


def image_stages(case: ImageCase, req, pre) -> dict:
    """What an image case ran: the precomputed stages (all of them: its decor is textured), the lights where
    the view or the map has any, and the normal-map path unless the decor is flat
    (:attr:`validation.io.maps.DecorMaps.flat`); its GT's BSDF."""
    return {"model": list(pre.stages) + (["lights"] if req.lights else [])
            + ([] if case.decor.flat else ["normal_map"]), "gt_bsdf": "decor_ggx"}
