"""The inputs of the run: thumbnails of the environment maps, and the settings and versions used."""
from __future__ import annotations

from .page import esc, img


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def light_text(light: dict) -> str:
    """One light in words: kind, where it is (and, for a spot, where it points and its cone), its intensity."""
    where = f"at {_vec(light['position'])} m"
    if light["type"] == "spot":
        where += (f" aimed at {_vec(light['target'])}, cutoff {light['cutoff_angle']:g}°, "
                  f"beam {light['beam_width']:g}°")
    return f"{light['type']} {where}, intensity {_vec(light['intensity'])} W/sr"


def engine_text(engine: dict | None, prefix: bool = True) -> str:
    """What an env map's run took from an engine instead of decorval's own precomputation, in words ("" for none)."""
    if not engine:
        return ""
    parts = []
    if "sh" in engine:
        parts.append(f"SH {engine['sh']['file']} ({engine['sh']['format']})")
    if "dual_paraboloid" in engine:
        d = engine["dual_paraboloid"]
        parts.append(f"dual paraboloid {d['folder']} ({d['resolution']}², {d['levels']} levels)")
    if "lut" in engine:
        parts.append(f"LUT {engine['lut']['file']} ({engine['lut']['axes'].replace('_', ' ')})")
    return ("engine data scored instead of the model's own: " if prefix else "") + "; ".join(parts)


def _envmap(em: dict) -> str:
    png = em.get("thumbnail_png")
    pic = img(em["name"], png) if png else "(no thumbnail in these results)"
    pre = ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in em.get("precompute_seconds", {}).items())
    lights = em.get("lights")
    lit = ("lights: " + "; ".join(map(light_text, lights)) if lights else "no virtual lights") if lights is not None \
        else "lights: not in these results"
    eng = engine_text(em.get("engine"))
    eng = f"<br><b>{esc(eng)}</b>" if eng else ""
    frame = em.get("ldr_frame")
    if frame:
        itm = (f"{frame['itmo']}: α {frame['boost']:g}, n {frame['exponent']:g}, β {frame['base']:g}"
               if frame["itmo"] == "iorns_rhee" else frame["itmo"])
        eng += (f"<br><b>an 8-bit LDR camera frame, lit through inverse tone mapping ({esc(itm)}): the lighting itself "
                f"is a reconstruction, and the scores are of the shading under it</b>")
    neg = em.get("negatives_clamped")
    if neg:
        eng += (f"<br>{neg['count']} slightly negative texels (down to {neg['most_negative']:.3g}, within "
                f"{neg['threshold']:.3g}: compression noise) set to 0")
    return (f"<figure>{pic}<figcaption><code>{esc(em['name'])}</code> {em['width']}×{em['height']}, "
            f"rotation {em['rotation_deg']:g}°<br><span class='small'>{esc(lit)}<br>precompute: {pre}{eng}</span>"
            f"</figcaption></figure>")


def envmaps_section(data, ctx) -> str | None:
    """A thumbnail of each env map (stored in the results by the run), its size, rotation and precompute time."""
    if not data["envmaps"]:
        return None
    return "\n".join(["<h2>Environment maps</h2><div class='thumbs'>", *map(_envmap, data["envmaps"]), "</div>"])


def _value(v) -> str:
    """A setting's value as a person writes it in a suite (TOML): true/false, numbers, strings, lists."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(map(_value, v)) + "]"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _flat(items: dict, prefix: str = "") -> list:
    """``(dotted key, value)`` of a nested table, in order: the keys a suite's ``[settings]`` takes."""
    out = []
    for k, v in items.items():
        if isinstance(v, dict):
            out += _flat(v, f"{prefix}{k}.")
        else:
            out.append((f"{prefix}{k}", v))
    return out


def _rows(title: str, items: dict) -> list:
    return [f"<tr><th class='l' colspan=2>{title}</th></tr>"] + [
        f"<tr><td class='l'><code>{esc(k)}</code></td><td class='l'>{esc(_value(v))}</td></tr>"
        for k, v in _flat(items)]


def settings_section(data, ctx) -> str | None:
    """The real-time and GT settings and the versions, then where the suite came from and the run's times."""
    cases = data["cases"]
    rt = _rows("real-time model", data["settings"])
    h = ["<h2>Settings</h2><table>" + rt[0], *rt[1:]]
    h += _rows("ground truth", data["gt_settings"])
    h.append(f"<tr><td class='l'>spp</td><td class='l'>{data['suite']['spp']}</td></tr>")
    h += _rows("versions", data["versions"])
    gt_s = sum(c["gt"]["seconds"] for c in cases)
    rt_s = sum(c["rt"]["seconds"] for c in cases)
    h.append(f"</table><p class='small'>Suite file {esc(data['suite']['file'])}; started {esc(str(data['started']))}, "
             f"finished {esc(str(data['finished']))}. GT render time {gt_s:.1f} s in all, real-time shading "
             f"{1000 * rt_s:.0f} ms in all (one view per call; informative only, not a benchmark).</p>")
    return "\n".join(h)
