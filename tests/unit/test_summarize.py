"""summarize (a sweep's smallest and largest value of each metric, with the design that has it)
against a plain loop over the rows, on random tables with ties, repeated designs, failed rows,
nan and infinities."""

import math

import numpy as np
import pandas as pd
import pytest

from flapcli.study.sweep import summarize


def _reference(df: pd.DataFrame, metrics: list[str], params: list[str] | None) -> list[dict]:
    """The definition, one row at a time: finite values of status ok; the designs within 1e-12
    of the extreme's size tie; the first of them by (parameters..., design id) represents them."""
    rows = [r for r in df.to_dict("records") if r["status"] == "ok"]
    out = []
    for m in metrics:
        vals = [(float(r[m]), r) for r in rows if math.isfinite(float(r[m]))]
        if not vals:
            continue
        row: dict = {"metric": m}
        for side, pick in (("min", min), ("max", max)):
            value = pick(v for v, _ in vals)
            tied = [(v, r) for v, r in vals if abs(v - value) <= 1e-12 * max(abs(value), 1e-300)]
            v, best = min(tied, key=lambda vr: (*(vr[1][p] for p in params or []), vr[1]["design_id"]))
            row[side], row[f"{side}_design"], row[f"{side}_ties"] = v, best["design_id"], len(tied)
            if params:
                row[f"{side}_parameters"] = {p: float(best[p]) for p in params}
        out.append(row)
    return out


@pytest.mark.parametrize("seed", range(40))
def test_summarize_is_the_row_by_row_definition(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 40))
    df = pd.DataFrame(
        {
            "design_id": [f"d{int(k):02d}" for k in rng.integers(0, 30, n)],  # repeats too
            "status": rng.choice(["ok", "ok", "ok", "failed"], n),
            "p": rng.choice([0.1, 0.2, 0.3], n),
            "q": rng.choice([1.0, 2.0], n),
            # ties within 1e-12 of the size, nan (no value) and infinities (left out)
            "m": rng.choice([1.0, 2.0, 1.0 + 1e-13, 2.0 - 1e-13, math.nan, math.inf, -math.inf], n),
            "w": rng.normal(size=n) * 1e-9,
            "k": rng.integers(0, 3, n),  # an integer metric (a rank)
        }
    )
    for params in (None, ["p", "q"], ["q", "p"]):
        got = summarize(df, ["m", "w", "k"], params)
        want = _reference(df, ["m", "w", "k"], params)
        assert [r["metric"] for r in got] == [r["metric"] for r in want]
        for g, w in zip(got, want, strict=True):
            assert g == w
            assert all(type(g[k]) is float for k in ("min", "max"))
