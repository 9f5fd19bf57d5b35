"""The fast table writer: the same text as pandas' CSV writer (users' scripts read both), in
chunks or whole, atomic; Parquet that reads back the same numbers."""

import os

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.errors import OutputError
from flapcli.report.tables import TableWriter, format_csv_rows, records_to_columns, write_table

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    a=st.lists(floats, min_size=1, max_size=30),
    b=st.lists(st.floats(-1e-300, 1e-300), min_size=1, max_size=30),
    flags=st.lists(st.booleans(), min_size=1, max_size=30),
    ints=st.lists(st.integers(-(2**40), 2**40), min_size=1, max_size=30),
)
def test_csv_rows_equal_pandas_output(a, b, flags, ints):
    """Floats to 10 significant digits (signed zeros, infinities, subnormals), NaN empty,
    booleans and integers as pandas writes them."""
    n = min(len(a), len(b), len(flags), len(ints))
    cols = {
        "a": np.array(a[:n]),
        "b": np.array(b[:n]),
        "flag": np.array(flags[:n]),
        "k": np.array(ints[:n], dtype=np.int64),
    }
    expect = pd.DataFrame(cols).to_csv(index=False, float_format="%.10g")
    assert ",".join(cols) + "\n" + format_csv_rows(cols) == expect


def test_chunks_make_the_same_file_as_one_write(tmp_path):
    rng = np.random.default_rng(3)
    cols = {"t": np.arange(1000) * 1e-3, "x": rng.normal(size=1000), "y": rng.normal(size=1000) * 1e-9}
    write_table(tmp_path / "whole.csv", cols)
    write_table(tmp_path / "chunked.csv", cols, chunk=77)
    assert (tmp_path / "whole.csv").read_bytes() == (tmp_path / "chunked.csv").read_bytes()
    back = pd.read_csv(tmp_path / "whole.csv")
    np.testing.assert_allclose(back["y"], cols["y"], rtol=5e-10)  # 10 significant digits
    assert oct((tmp_path / "whole.csv").stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


def test_nothing_is_visible_until_commit_and_abort_leaves_nothing(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old\n")
    w = TableWriter(target)
    w.write({"a": np.ones(3)})
    assert target.read_text() == "old\n"  # a reader sees the old file until the rename
    w.abort()
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
    with pytest.raises(RuntimeError), TableWriter(target) as w2:
        w2.write({"a": np.ones(3)})
        raise RuntimeError("a crash in the middle")
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
    with TableWriter(target) as w3:
        w3.write({"a": np.ones(2)})
    assert target.read_text() == "a\n1\n1\n"


def test_columns_may_not_change_between_chunks(tmp_path):
    w = TableWriter(tmp_path / "t.csv")
    w.write({"a": np.ones(2), "b": np.ones(2)})
    with pytest.raises(ValueError, match="columns changed"):
        w.write({"b": np.ones(2), "a": np.ones(2)})
    w.abort()


def test_unwritable_folder_is_an_output_error_naming_the_file(tmp_path):
    with pytest.raises(OutputError, match="missing/t.csv: cannot write"):
        TableWriter(tmp_path / "missing" / "t.csv")


def test_parquet_reads_back_the_same_numbers(tmp_path):
    pytest.importorskip("pyarrow")
    rng = np.random.default_rng(5)
    cols = {"t": np.arange(500) * 1e-3, "x": rng.normal(size=500), "ok": rng.random(500) > 0.5}
    write_table(tmp_path / "t.parquet", cols, "parquet", chunk=128)
    back = pd.read_parquet(tmp_path / "t.parquet")
    assert list(back.columns) == ["t", "x", "ok"]
    np.testing.assert_array_equal(back["x"].to_numpy(), cols["x"])  # binary: exact
    np.testing.assert_array_equal(back["ok"].to_numpy(), cols["ok"])


def test_records_become_typed_columns():
    rows = [{"i": 1, "f": 0.5, "b": True, "s": "x"}, {"i": 2, "f": None, "b": False, "s": "y"}]
    c = records_to_columns(rows)
    assert c["i"].dtype == np.int64 and c["b"].dtype == bool and c["s"].dtype == object
    assert np.isnan(c["f"][1])
