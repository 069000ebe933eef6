"""The stability checks at the extremes of the shader's inputs (``stability = true`` in the suite)."""
from __future__ import annotations

from .page import esc

INTRO = ("<p>{ok} of {n} checks hold (<code>validation/cases/stability.py</code>: the shader's "
         "outputs finite over roughness 0 … 1, view zenith 0 … 89.9°, metallic and base colour 0 and 1, normals "
         "tilted below the view, under black, constant, hot-pixel, 1e5-sun, float16-limit, 1e37 and 8×4 maps; "
         "furnace identities; LUT bounds and its float64 reference; the lod at pdf 0 and ∞; the "
         "dual-paraboloid seam).</p>")


def stability_section(data, ctx) -> str | None:
    """Each check's value against its bound, green where it holds and red where it does not."""
    st = data.get("stability")
    if not st:
        return None
    h = ["<h2>Stability at the extremes</h2>", INTRO.format(ok=sum(c["ok"] for c in st), n=len(st)),
         "<table><tr><th class='l'>check</th><th>value</th><th>bound</th><th class='l'>detail</th></tr>"]
    for c in st:
        colour = "#dfd" if c["ok"] else "#fbb"
        h.append(f"<tr style='background:{colour}'><td class='l'>{esc(c['name'])}</td><td>{c['value']:.3g}</td>"
                 f"<td>{c['bound']:.3g}</td><td class='l'>{esc(c['detail'])}</td></tr>")
    h.append("</table>")
    return "\n".join(h)
