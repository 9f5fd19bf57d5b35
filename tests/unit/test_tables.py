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


# --------------------------------------------------------------------------- forked writer
forks = pytest.mark.skipif(not hasattr(os, "fork") or not os.path.isdir("/proc/self/fd"), reason="Linux")


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir())


@forks
@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_forked_writer_writes_the_same_file(tmp_path, fmt):
    """The chunks formatted by a forked process make byte for byte the file this process
    writes; nothing is visible until the commit, which reports the rows."""
    if fmt == "parquet":
        pytest.importorskip("pyarrow")
    from flapcli.report.tables import ForkedTableWriter

    rng = np.random.default_rng(7)
    n = 3000
    cols = {"t": np.arange(n) * 1e-3, "x": rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, n)}
    cols["x"][::97] = np.nan
    files = []
    for cls in (TableWriter, ForkedTableWriter):
        path = tmp_path / f"{cls.__name__}.{fmt}"
        w = cls(path, fmt)
        for i in range(0, n, 700):
            w.write({k: v[i : i + 700] for k, v in cols.items()})
        assert not path.exists()
        w.commit()
        assert w.rows == n
        files.append(path.read_bytes())
    assert files[0] == files[1]
    assert _leftovers(tmp_path) == sorted(f"{c}.{fmt}" for c in ("TableWriter", "ForkedTableWriter"))


@forks
def test_a_forked_writer_fails_at_the_commit_and_leaves_nothing(tmp_path):
    """What the forked process could not write is raised at the commit (an OutputError naming
    the file); when it died, the commit says so; an abort leaves nothing, or the ``.partial``
    file when asked to keep it."""
    import signal

    from flapcli.report.tables import ForkedTableWriter

    w = ForkedTableWriter(tmp_path / "t.csv")
    w.write({"a": np.ones(2), "b": np.ones(2)})
    w.write({"b": np.ones(2), "a": np.ones(2)})  # (raised by the forked process, reported at the end)
    with pytest.raises(OutputError, match=r"t\.csv: cannot write .*columns changed"):
        w.commit()
    assert _leftovers(tmp_path) == []
    w = ForkedTableWriter(tmp_path / "t.csv")
    w.write({"a": np.ones(2)})
    os.kill(w._pid, signal.SIGKILL)
    with pytest.raises(OutputError, match=r"t\.csv: cannot write \(the process writing it died\)"):
        w.commit()
    assert _leftovers(tmp_path) == []
    w = ForkedTableWriter(tmp_path / "t.csv")
    w.write({"a": np.ones(2)})
    w.abort()
    w.abort()  # (once is enough)
    assert _leftovers(tmp_path) == []
    w = ForkedTableWriter(tmp_path / "t.csv", partial=True)
    w.write({"a": np.ones(2)})
    w.abort(keep=True)
    assert (tmp_path / "t.csv.partial").read_text() == "a\n1\n1\n"


@forks
def test_a_forked_writer_holds_no_pipe_of_this_process(tmp_path):
    """The forked process closes the descriptors it inherited: a pipe this process closes
    reads as ended at once (a figure child waiting for the end of its input does not wait for
    the table)."""
    import select

    from flapcli.report.tables import ForkedTableWriter

    r, w = os.pipe()
    writer = ForkedTableWriter(tmp_path / "t.csv")
    try:
        os.close(w)
        ready, _, _ = select.select([r], [], [], 10.0)
        assert ready and os.read(r, 1) == b""  # the end, with the writer still running
    finally:
        os.close(r)
        writer.abort()
