"""The ``decorval`` command: one module per sub-command (``add_parser`` and ``main``), like asv's ``commands/``.

Sub-commands::

    decorval run SUITE.toml --out DIR [--set KEY=VALUE ...] [--gt-cache DIR | --no-gt-cache] [--baseline B]
                                           run a suite: DIR/results.json and DIR/report.html (and gate it)
    decorval compare BASELINE CURRENT [--json F] [--junit F]
                                           the regression gate: exit 1 when a case regressed
    decorval baseline accept RUN_DIR       keep a run as its suite's baseline (reports/baselines/SUITE)
    decorval report RESULTS.json [--out]   rebuild the HTML report from a results file
    decorval sh ENVMAP.exr [--json]        order-3 SH coefficients of an env map
    decorval export ENVMAP.exr --out DIR [--format gltf,filament,unity,decorval] [--set KEY=VALUE ...]
                                           the model's SH, LUT and dual paraboloid in engine formats
    decorval export-case SUITE.toml --material M --envmap E --theta T [--phi P] --out DIR
                                           a case's GT scene as Mitsuba XML, with its env map
    decorval sweep SUITE.toml --vary KEY=V1,V2 [--vary ...] --out DIR
                                           error vs measured cost of every combination; Pareto plot
    decorval tune SUITE.toml --target 'p95_rel_error<=0.02' --vary ... --out DIR
                                           the cheapest combination meeting the target
    decorval decompose SUITE.toml --material M --envmap E --theta T [--phi P] [--json]
                                           the approximation ladder of one case
    decorval bench [--sizes 1024x512,...] [--backend llvm|cuda] --out DIR
                                           precompute stages and forward pass timed (seed's Table 1)

Ctrl-C exits 130 and SIGTERM 143, each with one line, after ``results.json`` is written with the
cases finished so far (the journals hold them for a resume). Bad input (a suite key, a missing file,
an unusable libLLVM) ends with one line on stderr and exit status 2: each sub-command imports what
it needs when it runs, inside :func:`main`'s error handling, so that nothing fails before it can be
reported. A full disk, a quota or a read-only or failing device while a run writes is one line and exit
status 74 (the journal keeps the finished cases; the run resumes). Anything else is a bug: one line
(``internal error: ...``), its traceback in ``OUT/error.log`` (or ``~/.cache/decorval/error.log``:
nothing is written outside ``--out`` and the cache), exit status 70.

May import every layer: :mod:`validation.run`, :mod:`validation.report`, :mod:`validation.bench` and
what they build on.
"""
from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import threading

from realtime_model import BackendError  # no drjit import: safe before the libLLVM check

from ..io.errors import InputError
from . import baseline, bench, compare, decompose, export, export_case, report, run, sh, sweep
from .common import Parser, exit_status_text, version_text

EXIT_BAD_INPUT = 2
#: Exit status after SIGTERM (128 + 15, as a shell reports a process the signal ended).
EXIT_TERMINATED = 143
#: Exit status when stdout's reader went away (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141
#: Exit status when the machine cannot store what a run writes (a full disk, a quota, a read-only or failing
#: device): EX_IOERR of sysexits.h.
EXIT_IO = 74
_IO_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO}
#: Exit status when the Dask scheduler went away mid-run (the journal keeps what came back; rerun to resume):
#: EX_TEMPFAIL of sysexits.h.
EXIT_CLUSTER_LOST = 75
#: Exit status of a bug (an unexpected exception): EX_SOFTWARE of sysexits.h.
EXIT_INTERNAL = 70
#: One module per sub-command, each with ``add_parser(sub)`` and ``main(args)``.
COMMANDS = (run, compare, baseline, report, sh, export, export_case, sweep, bench, decompose)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="decorval", description="Validate real-time IBL of decor against Mitsuba 3 GT.",
               epilog=exit_status_text(None), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=version_text())
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for cmd in COMMANDS:
        cmd.add_parser(sub)
    for name, sp in sub.choices.items():  # every --help ends with the exit statuses of its command
        sp.epilog = "\n\n".join(x for x in (sp.epilog, exit_status_text(name)) if x)
        sp.formatter_class = argparse.RawDescriptionHelpFormatter
    return p


class Terminated(KeyboardInterrupt):
    """SIGTERM (``timeout``, batch schedulers), raised where the process is, as Ctrl-C's KeyboardInterrupt is."""


#: The signals (SIGINT, SIGTERM) that arrived: a render's C++ may wrap the interrupt in an error of its own.
_SIGNALS = []


def _on_signal(signum, frame):
    _SIGNALS.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


#: The native modules a sub-command needs: imported with SIGINT and SIGTERM blocked (:func:`_import_native`).
NATIVE = {"run": ("validation.gt.variant",), "sweep": ("validation.gt.variant",), "tune": ("validation.gt.variant",),
          "decompose": ("validation.gt.variant",), "bench": ("realtime_model._dr",), "sh": ("realtime_model._dr",)}


def _import_native(command: str) -> None:
    """Import drjit and Mitsuba (through the modules that check libLLVM first) with SIGINT and SIGTERM held
    back: an exception raised inside a native module's initialisation leaves it half made, and the next
    import of it aborts the process (nanobind's duplicate-key error). A signal that came meanwhile is
    delivered once the import is done, where it interrupts as any other."""
    import importlib
    names = NATIVE.get(command, ())
    if not names or threading.current_thread() is not threading.main_thread():
        return
    held = {signal.SIGINT, signal.SIGTERM}
    signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        for name in names:
            importlib.import_module(name)
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, held)


def _interrupt_in(exc: BaseException):
    """The Ctrl-C or SIGTERM an error stands for (drjit wraps one raised inside a render), or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    if signal.SIGTERM in _SIGNALS:
        return Terminated()
    return KeyboardInterrupt() if signal.SIGINT in _SIGNALS else None


def internal_error(exc: BaseException, args) -> int:
    """A bug, not bad input: one line naming it and the log that holds its traceback (``OUT/error.log``
    of a command with ``--out``, else ``~/.cache/decorval/error.log``); exit :data:`EXIT_INTERNAL`."""
    import traceback
    from pathlib import Path
    out = getattr(args, "out", None)
    home_log = Path.home() / ".cache" / "decorval" / "error.log"
    log = Path(out) / "error.log" if out and Path(out).is_dir() else home_log
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        with open(log, "a") as fh:
            fh.write(f"decorval {' '.join(sys.argv[1:])}\n{text}\n")
        where = f"details in {log}"
    except OSError:
        where = "the log could not be written: " + " | ".join(text.strip().splitlines()[-3:])
    msg = " ".join(str(exc).split()) or type(exc).__name__
    print(f"decorval: internal error: {type(exc).__name__}: {msg[:200]} ({where})", file=sys.stderr)
    return EXIT_INTERNAL


def _interrupted(exc: KeyboardInterrupt, quiet: bool = False) -> int:
    """Exit 143 after SIGTERM and 130 after Ctrl-C, with one line (none when ``quiet``: it was said).

    An interrupt that did not come through :func:`_on_signal` (raised by a render's C++ after it saw the
    signal first) is recorded as if it had, so that the signal, still pending for Python, is ignored on the
    way out instead of ending the exit with a status of -2."""
    if not _SIGNALS:
        _SIGNALS.append(signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT)
    terminated = isinstance(exc, Terminated) or signal.SIGTERM in _SIGNALS
    if not quiet:
        print("decorval: terminated (SIGTERM); finished cases are in results.json and its journal" if terminated
              else "decorval: interrupted; finished cases are in results.json", file=sys.stderr)
    return EXIT_TERMINATED if terminated else 130


def _bad_input(exc: Exception) -> int:
    """Bad input: its message on one line (a newline a value brought in is shown as ``\\n``), exit 2."""
    msg = str(exc).replace("\r", "\\r").replace("\n", "\\n")
    print(f"decorval: error: {msg if len(msg) <= 2000 else msg[:2000] + ' [...]'}", file=sys.stderr)
    return EXIT_BAD_INPUT


def main(argv=None) -> int:
    """The ``decorval`` command (``argv``: its arguments; None for the process's own)."""
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:  # a signal in the last instant, after the command's own handling
        return _interrupted(exc, quiet=bool(_SIGNALS) and len(_SIGNALS) > 1)


def _main(argv) -> int:
    try:
        args = build_parser().parse_args(argv)
    except InputError as exc:
        return _bad_input(exc)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)} if main_thread else {}
    _SIGNALS.clear()
    try:
        if getattr(args, "gt_variant", None):  # read when Mitsuba loads (validation.gt.variant)
            from ..config.bounds import GT_VARIANT_ENV
            os.environ[GT_VARIANT_ENV] = args.gt_variant
        _import_native(args.command)
        return args.func(args)
    except KeyboardInterrupt as exc:
        return _interrupted(exc)
    except BrokenPipeError:  # stdout closed by its reader (``decorval sh ... | head``): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except (InputError, BackendError) as exc:
        return _bad_input(exc)
    except OSError as exc:
        interrupt = _interrupt_in(exc)
        if interrupt is not None:
            return _interrupted(interrupt)
        if exc.errno not in _IO_ERRNOS:
            return internal_error(exc, args)
        where = f" {exc.filename}" if exc.filename else ""
        print(f"decorval: error: cannot {'read' if exc.errno == errno.EIO else 'write'}{where}: {exc.strerror}; the "
              f"cases finished so far are in the run's journal, and the run resumes once the disk is fixed",
              file=sys.stderr)
        return EXIT_IO
    except Exception as exc:
        from ..run.cluster import ClusterLost
        from ..run.runner import NonFiniteResults
        interrupt = _interrupt_in(exc)
        if interrupt is not None:
            return _interrupted(interrupt)
        if isinstance(exc, ClusterLost):
            print(f"decorval: error: {exc}", file=sys.stderr)
            return EXIT_CLUSTER_LOST
        if not isinstance(exc, NonFiniteResults):
            return internal_error(exc, args)
        print(f"decorval: error: {exc}", file=sys.stderr)
        return 1
    finally:
        for s, handler in previous.items():
            # the process's own command, once a signal came: a signal still pending (raised by Mitsuba's
            # threads, or a second Ctrl-C) must not end the exit with a traceback or a status of -2
            signal.signal(s, signal.SIG_IGN if argv is None and _SIGNALS else handler)


if __name__ == "__main__":
    sys.exit(main())
