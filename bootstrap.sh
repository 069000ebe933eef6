#!/usr/bin/env bash
# Set up decorval on a fresh machine (Debian 12, Python >= 3.11) and run it.
#
#   bash bootstrap.sh quick   # the quick accuracy report -> reports/quick/report.html
#   bash bootstrap.sh test    # the test suite (pytest, without the nightly checks)
#   bash bootstrap.sh nightly # the nightly accuracy report, gated against reports/baselines/nightly,
#                             # and the nightly tests: fails on a regression or a failing test
#
# Idempotent: it installs what is missing and nothing else.
#  1. libLLVM >= 16 for drjit's LLVM backend (Debian's libllvm19; needs root
#     and apt-get). libLLVM 14/15 make drjit abort the process.
#  2. Debian's chromium, for the report's check in a real browser (test and
#     nightly; without root the test skips and says so).
#  3. a virtual environment in .venv with decorval installed (editable) and
#     its test dependencies.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

say() { echo "bootstrap: $*" >&2; }

have_good_llvm() {
    ldconfig -p 2>/dev/null | grep -Eq 'libLLVM(-(1[6-9]|[2-9][0-9])\.so|\.so\.(1[6-9]|[2-9][0-9]))' && return 0
    ls /usr/lib/*/libLLVM-1[6-9].so* /usr/lib/*/libLLVM.so.1[6-9]* /usr/lib/llvm-1[6-9]/lib/libLLVM*.so* >/dev/null 2>&1
}

apt_install() {
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        say "cannot install $* (needs root and apt-get); install it and run again"
        exit 2
    fi
    say "installing $*"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq "$@" >/dev/null 2>&1 || { apt-get update -qq >/dev/null && apt-get install -y -qq "$@" >/dev/null; }
}

if [ "$(uname -s)" = Linux ] && ! have_good_llvm; then
    apt_install libllvm19
    ldconfig
fi

# the report's browser check (tests/validation/report/test_browser.py); the tests skip it without one
if [ "$(uname -s)" = Linux ] && ! command -v chromium >/dev/null 2>&1 && [ "${1:-}" != quick ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        say "installing chromium (the report's check in a real browser)"
        export DEBIAN_FRONTEND=noninteractive
        apt-get install -y -qq chromium >/dev/null 2>&1 || { apt-get update -qq >/dev/null 2>&1 \
            && apt-get install -y -qq chromium >/dev/null 2>&1; } || say "could not install chromium; its test skips"
    else
        say "no chromium and no root to install it: the report's browser test skips"
    fi
fi

PY=${PYTHON:-python3}
if ! "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    say "decorval needs Python >= 3.11 (found: $("$PY" --version 2>&1 || echo none)); set PYTHON=/path/to/python3.11"
    exit 2
fi
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv 2>/dev/null || { apt_install python3-venv; rm -rf .venv; "$PY" -m venv .venv; }
fi
stamp=.venv/.decorval-installed
want=$(sha256sum pyproject.toml | cut -c1-16)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    say "installing decorval and its dependencies into .venv"
    .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]' 2> >(grep -v '^WARNING: Location' >&2)
    echo "$want" > "$stamp"
fi

case "${1:-}" in
    quick)   exec .venv/bin/decorval run scenes/suites/quick.toml --out reports/quick ;;
    test)    exec .venv/bin/python -m pytest -q ;;
    nightly) gate=0
             .venv/bin/decorval run scenes/suites/nightly.toml --out reports/nightly \
                 --baseline reports/baselines/nightly --junit reports/nightly/gate.xml || gate=$?
             tests=0
             .venv/bin/python -m pytest -q -m nightly || tests=$?
             [ "$gate" = 0 ] || say "nightly gate failed (exit $gate): reports/nightly/compare.html"
             [ "$gate" = 0 ] && [ "$tests" = 0 ] ;;
    *)       say "usage: bash bootstrap.sh quick|test|nightly"; exit 2 ;;
esac
