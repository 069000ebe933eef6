"""What a run prints while it works: a line per finished case (to ``progress``, None for none) and the
warnings, which go to stderr whatever ``progress`` is."""
from __future__ import annotations

import sys

from ..analysis.gt_check import exact_check
from ..analysis.noise import GT_NOISE_FACTOR, MIN_ERROR_TO_RESOLVE


def fmt_time(s: float) -> str:
    s = int(round(s))
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


def _warn(text: str) -> None:
    print(f"decorval: warning: {text}", file=sys.stderr, flush=True)


def resume_warning(text: str) -> None:
    """What a resumed run could not take from its journals (stderr)."""
    _warn(text)


def resuming(progress, cases: int, images: int) -> None:
    if progress is not None:
        print(f"decorval: resuming: {cases} cases and {images} image cases are done", file=progress, flush=True)


def env_line(progress, env, seconds: float | None = None) -> None:
    """Before an env map's preparation (``seconds`` None) and after it: a large map takes a while."""
    if progress is None:
        return
    if seconds is None:
        print(f"decorval: env map {env.name} ({env.file.name}): its precomputation (SH, dual paraboloid, LUT), "
              f"exact irradiance and sampler ...", file=progress, flush=True)
    else:
        print(f"decorval: env map {env.name} ready in {fmt_time(seconds)}", file=progress, flush=True)


def case_line(progress, done: int, total: int, rec: dict, elapsed: float) -> None:
    if progress is None:
        return
    err = rec["error"]
    eta = elapsed / done * (total - done)
    check = exact_check(rec)
    z = None if check is None else check["z"]
    zs = f", exact-vs-GT z {z:+.1f}" if z is not None else ""
    if check is not None and check["confirm_z"] is not None:
        zs += f", independent check z {check['confirm_z']:+.1f}" + (": GT SUSPECT" if rec.get("gt_suspect") else "")
    rel = "n/a" if err["rel"]["luminance"] is None else f"{100 * err['rel']['luminance']:+.2f}%"
    noise = "n/a" if err["gt_rel_stderr"] is None else f"{100 * err['gt_rel_stderr']:.2f}%"
    print(f"[{done}/{total}] {rec['material']} / {rec['envmap']} theta={rec['theta_deg']:g} "
          f"phi={rec['phi_deg']:g}: rel {rel} (GT noise {noise}{zs}) elapsed {fmt_time(elapsed)}, "
          f"left ~{fmt_time(eta)}", file=progress, flush=True)


def image_line(progress, done: int, total: int, rec: dict, elapsed: float) -> None:
    if progress is None:
        return
    mt = rec["metrics"]
    print(f"[image {done}/{total}] {rec['decor']} / {rec['envmap']} / {rec['view']}: mean |rel| "
          f"{100 * mt['mean_abs_rel']:.2f}%, dE_ITP {mt['delta_E_ITP_mean']:.2f}, FLIP "
          f"{mt['flip_hdr_mean']:.3f} (GT noise {100 * mt['gt_rel_stderr_median']:.2f}%/px) "
          f"elapsed {fmt_time(elapsed)}", file=progress, flush=True)


def images_noise_warning(nz: dict) -> None:
    if not nz["met"]:
        _warn(f"image GT noise {100 * nz['worst_median_rel_stderr']:.1f}% per pixel (median, worst image) is above "
              f"the target {100 * nz['target']:g}%; images.spp = {nz['spp_needed']} would reach it")


def stability_warning(checks: list) -> None:
    failed = [c for c in checks if not c["ok"]]
    if failed:
        _warn(f"{len(failed)} stability checks fail (first: {failed[0]['name']}: "
              f"{failed[0]['value']:.3g} > {failed[0]['bound']:.3g})")


def gt_noise_warning(chk: dict) -> None:
    if chk["cases_below"]:
        more = (f"; spp = {chk['spp_needed']} would resolve those above {100 * MIN_ERROR_TO_RESOLVE:g}%"
                if chk["spp_needed"] else "")
        _warn(f"{chk['cases_below']} of {chk['cases']} errors are smaller than {GT_NOISE_FACTOR:g}x their GT noise "
              f"(errors above ~{100 * chk['resolved_above']:.2f}% are resolved){more}")


def _names(labels: list, most: int = 5) -> str:
    return "; ".join(labels[:most]) + (f"; and {len(labels) - most} more" if len(labels) > most else "")


def gt_check_warnings(chk: dict) -> None:
    """The GT-suspect cases and the cases whose lights vary across the GT's footprint, by name."""
    if chk["suspect"]:
        _warn(f"{len(chk['suspect'])} cases are GT-suspect: GT and the exact reference disagree beyond "
              f"|z| = {chk['z_resolved']:g} in two independent checks, so their errors are not the shader's: "
              f"{_names(chk['suspect'])}")
    if chk["footprint_exceeded"]:
        _warn(f"{len(chk['footprint_exceeded'])} cases: a light's radiance varies across the GT's footprint by "
              f"more than {chk['footprint_tolerance']:g} x the GT noise: {_names(chk['footprint_exceeded'])}")
