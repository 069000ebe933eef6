"""Faults: twenty runs killed at random points (:mod:`faults`), each resumed to the end and compared with an
uninterrupted run. Outcome ``interrupt`` when the results are identical and nothing was lost."""
import random
import tempfile
import threading
from pathlib import Path

import faults
from campaign import Probe

_REFERENCE = []
_LOCK = threading.Lock()


def _reference():
    with _LOCK:
        if not _REFERENCE:
            _REFERENCE.append(faults.reference(Path(tempfile.mkdtemp(prefix="decorval-faults-ref-"))))
    return _REFERENCE[0]


def _trial(seed: int):
    def run(folder: Path, env: dict):
        rec = faults.trial(*_reference(), folder / "out", random.Random(seed))  # (inside the allowed out/)
        kills = ", ".join(f"{k.get('signal')} after {k.get('stage')} at {k.get('at_s')} s (exit {k.get('rc')})"
                          for k in rec["kills"])
        problems = rec["problems"]
        if not problems:
            return "interrupt", f"{kills}; resumed {rec.get('resumed')}: identical"
        text = "; ".join(problems)
        kind = ("traceback" if "traceback" in text else "lost" if text.startswith("lost") or "lost:" in text
                else "hang" if "no exit" in text else "wrong")
        return kind, f"{kills}: {text}"
    return run


PROBES = [Probe(f"faults-kill-{i:02d}", "faults", run=_trial(1000 + i), timeout=900) for i in range(20)]
