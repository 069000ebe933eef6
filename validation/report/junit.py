"""The gate's record as JUnit XML, one ``<testcase>`` per angle case and per image case, for a CI's test tab.

A ``regressed``, ``missing`` or ``untested`` case is a ``<failure>`` whose message gives the baseline,
the current value, their difference and its z (or why it could not be tested); ``added`` cases are
skipped (``<skipped>``, nothing to compare); every other verdict passes, with the numbers in
``<system-out>``. The suite's properties hold the
rules (alpha, tolerance) and the number of tests of the family.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from ..analysis.gate import FAILING
from .page import signed_pct


_XML_BAD = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def xml_text(value) -> str:
    """``value`` as text XML 1.0 can hold: characters it forbids (control characters, lone surrogates) escaped."""
    return _XML_BAD.sub(lambda m: ascii(m.group())[1:-1], str(value))


def _numbers(row: dict) -> str:
    t = row.get("test") or {}
    if row["kind"] == "case" and t.get("difference") is not None:
        return (f"baseline {signed_pct(t['baseline']['rel_error'], 3)} "
                f"(GT noise {100 * t['baseline']['stderr']:.3f}%), "
                f"current {signed_pct(t['current']['rel_error'], 3)} (GT noise {100 * t['current']['stderr']:.3f}%), "
                f"difference {signed_pct(t['difference'], 3)}, z {t['z']:+.2f}, p {t['p']:.2g} (Holm level "
                f"{t['level']:.2g}), |error| {signed_pct(t['worsening'], 3)}")
    if row["kind"] == "image" and "failing_pixels" in t:
        return (f"baseline mean |rel| {100 * t['baseline']['mean_abs_rel']:.3f}%, current "
                f"{100 * t['current']['mean_abs_rel']:.3f}%, {t['failing_pixels']} of {t['pixels']} pixels fail "
                f"({100 * t['failing_fraction']:.2f}%), image p {t['p']:.2g} (Holm level {t['level']:.2g}), "
                f"largest pixel |z| {t['max_abs_z'] if t['max_abs_z'] is None else round(t['max_abs_z'], 2)}")
    return row.get("reason", "")


def junit_xml(record: dict) -> bytes:
    """The JUnit XML document of a gate record (:func:`validation.analysis.gate.compare_runs` plus its
    ``baseline``/``current`` descriptions)."""
    rows = record["rows"]
    fails = sum(r["verdict"] in FAILING for r in rows)
    skipped = sum(r["verdict"] == "added" for r in rows)
    notes = record.get("notes", [])
    n_tests = len(rows) + len(notes)
    suites = ET.Element("testsuites", name="decorval compare", tests=str(n_tests), failures=str(fails))
    name = xml_text(record.get("current", {}).get("suite") or "run")
    suite = ET.SubElement(suites, "testsuite", name=f"decorval gate: {name}", tests=str(n_tests),
                          failures=str(fails), errors="0", skipped=str(skipped))
    props = ET.SubElement(suite, "properties")
    for k, v in (("alpha", record["rules"]["alpha"]), ("tolerance_pp", record["rules"]["tolerance_pp"]),
                 ("pixel_fraction", record["rules"]["pixel_fraction"]), ("tests", record["tests"]),
                 ("baseline", record.get("baseline", {}).get("path", "")),
                 ("current", record.get("current", {}).get("path", ""))):
        ET.SubElement(props, "property", name=k, value=xml_text(v))
    for r in rows:
        cls = f"{name}.{'cases' if r['kind'] == 'case' else 'images'}"
        tc = ET.SubElement(suite, "testcase", classname=cls, name=xml_text(r["label"]), time="0")
        text = xml_text(_numbers(r))
        if r["verdict"] in FAILING:
            f = ET.SubElement(tc, "failure", type=r["verdict"],
                              message=f"{r['verdict']}: {text}" if text else r["verdict"])
            f.text = text
        elif r["verdict"] == "added":
            ET.SubElement(tc, "skipped", message="added: not in the baseline")
        if text:
            ET.SubElement(tc, "system-out").text = f"{r['verdict']}: {text}"
    for note in notes:
        tc = ET.SubElement(suite, "testcase", classname=f"{name}.notes",
                           name=xml_text(f"{note['what']}: {note['key']}"), time="0")
        ET.SubElement(tc, "system-out").text = xml_text(f"baseline {note['baseline']!r}, current {note['current']!r}")
    ET.indent(suites)
    return ET.tostring(suites, encoding="utf-8", xml_declaration=True)
