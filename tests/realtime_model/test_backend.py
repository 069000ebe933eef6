import sys

import pytest

from realtime_model._backend import BackendError, MIN_LLVM_MAJOR, choose_libllvm, llvm_major


@pytest.mark.parametrize("path,major", [
    ("/usr/lib/x86_64-linux-gnu/libLLVM-19.so", 19),
    ("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", 19),
    ("/usr/lib/x86_64-linux-gnu/libLLVM-14.0.6.so.1", 14),
    ("/usr/lib/llvm-17/lib/libLLVM.so", 17),
    ("/opt/libfoo.so", None),
])
def test_llvm_major_parses_debian_names(path, major):
    assert llvm_major(path) == major


def test_newest_usable_libllvm_is_chosen():
    cands = [(19, "/x/libLLVM.so.19.1"), (15, "/x/libLLVM-15.so.1"), (14, "/x/libLLVM-14.so.1")]
    assert choose_libllvm(None, cands) == "/x/libLLVM.so.19.1"


def test_only_llvm_14_15_gives_one_line_advice():
    with pytest.raises(BackendError) as exc:
        choose_libllvm(None, [(15, "/x/libLLVM-15.so.1"), (14, "/x/libLLVM-14.so.1")])
    msg = str(exc.value)
    assert "\n" not in msg and "apt-get install libllvm19" in msg and "14, 15" in msg
    assert MIN_LLVM_MAJOR == 16


def test_no_libllvm_at_all():
    with pytest.raises(BackendError, match="found: none"):
        choose_libllvm(None, [])


def test_user_path_to_bad_version_is_refused(tmp_path):
    bad = tmp_path / "libLLVM-15.so"
    bad.write_bytes(b"")
    with pytest.raises(BackendError, match="libLLVM 15"):
        choose_libllvm(str(bad), [(19, "/x/libLLVM.so.19.1")])


def test_user_path_missing_is_refused():
    with pytest.raises(BackendError, match="does not exist"):
        choose_libllvm("/nonexistent/libLLVM-19.so", [])


def test_user_path_to_good_version_is_kept():
    from realtime_model._backend import find_libllvm
    good = [p for major, p in find_libllvm() if major >= 16]
    if not good:
        pytest.skip("no libLLVM >= 16 on this machine")
    assert choose_libllvm(good[0], []) == good[0]


@pytest.mark.parametrize("make", ["text", "empty", "folder", "elf_not_llvm", "link_to_nothing", "fifo"])
def test_user_path_that_is_no_libllvm_is_one_line_of_bad_input(tmp_path, make):
    """drjit dies with SIGFPE on a library that is not libLLVM: such a path is refused before it loads one."""
    import shutil
    p = tmp_path / "libLLVM-19.so"
    if make == "text":
        p.write_text("not a library\n")
    elif make == "empty":
        p.write_bytes(b"")
    elif make == "folder":
        p.mkdir()
    elif make == "elf_not_llvm":
        shutil.copy(sys.executable, p)
    elif make == "fifo":
        import os
        os.mkfifo(p)
    else:
        p.symlink_to(tmp_path / "nothing")
    with pytest.raises(BackendError) as exc:
        choose_libllvm(str(p), [])
    assert "\n" not in str(exc.value) and "DRJIT_LIBLLVM_PATH" in str(exc.value)
