"""The dual paraboloid's resampling operators kept on disk: read back as built, rebuilt when damaged."""
import numpy as np

from realtime_model import dp_resampling as R
from validation.cases.operators import OperatorStore, store_beside


def test_a_stored_operator_reads_back_and_a_damaged_or_foreign_one_is_none(tmp_path):
    store = OperatorStore(tmp_path / "ops")
    op = R.build_operator(32, 16, 8, 2, True, 10.0)
    assert store.load(op.key) is None
    store.save(op)
    back = store.load(op.key)
    assert back is not None and np.array_equal(back.weight, op.weight) and np.array_equal(back.row_start, op.row_start)
    other = R.operator_key(32, 16, 8, 3, True, 10.0)
    assert store.load(other) is None
    p = store._path(op.key)
    p.write_bytes(p.read_bytes()[:100])  # cut short
    assert store.load(op.key) is None


def test_the_store_lives_in_the_gt_cache_folder_unless_its_variable_names_one(tmp_path, monkeypatch):
    class Cache:
        root = tmp_path / "gt"
    monkeypatch.delenv("DECORVAL_OPERATOR_CACHE")
    assert store_beside(Cache()).root == tmp_path / "gt" / "dp-operators"
    monkeypatch.setenv("DECORVAL_GT_CACHE", str(tmp_path / "default"))
    assert store_beside(None).root == tmp_path / "default" / "dp-operators"
    monkeypatch.setenv("DECORVAL_OPERATOR_CACHE", str(tmp_path / "ops"))
    assert store_beside(Cache()).root == store_beside(None).root == tmp_path / "ops"


def test_an_unwritable_store_only_costs_a_rebuild(tmp_path):
    (tmp_path / "file").write_text("x")
    store = OperatorStore(tmp_path / "file" / "ops")  # a folder cannot be made inside a file
    store.save(R.build_operator(32, 16, 8, 1, True, 0.0))
    assert store.load(R.operator_key(32, 16, 8, 1, True, 0.0)) is None
