"""What the sections of the run report share, read once from the results: the axes of the suite
(env maps, materials, view angles), the per-cell summary and where the results' files lie."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.summary import by_env_material_theta


@dataclass(frozen=True)
class ReportContext:
    """The run's axes in the order the results hold them, the summary per (env, material, theta), and
    ``results_dir``, the directory the paths in the results are relative to."""

    results_dir: Path
    envs: tuple
    mats: tuple
    thetas: tuple
    phis: tuple
    summary: dict

    @classmethod
    def of(cls, data: dict, results_dir) -> "ReportContext":
        cases = data["cases"]
        return cls(results_dir=Path(results_dir),
                   envs=tuple(dict.fromkeys(c["envmap"] for c in cases)),
                   mats=tuple(dict.fromkeys(c["material"] for c in cases)),
                   thetas=tuple(sorted({c["theta_deg"] for c in cases})),
                   phis=tuple(sorted({c["phi_deg"] for c in cases})),
                   summary=by_env_material_theta(cases))
