import json

from typer.testing import CliRunner

from flapcli.cli import app

runner = CliRunner()

KEYS = (
    "inputs",
    "rank",
    "singular_values",
    "condition_number",
    "condition_number_scaled",
    "uncontrollable_directions",
    "hover_controllability_rank",
    "gramian_min_eig",
    "attainable",
)


def test_rank_json_contract(tmp_path):
    out = tmp_path / "r"
    res = runner.invoke(app, ["rank", "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert "hover_modes" in d and len(d["hover_modes"]) == 12
    for s, r in (("sccpfm", 4), ("bobweight", 5), ("bias", 6)):
        for k in KEYS:
            assert k in d[s]
        assert d[s]["rank"] == r
    for f in ("rank.csv", "summary.json", "singular_values.png", "manifest.json"):
        assert (out / f).exists()


def test_rank_single_scheme_and_bad_option(tmp_path):
    res = runner.invoke(app, ["rank", "--scheme", "bias", "--json", "--out", str(tmp_path / "a")])
    assert res.exit_code == 0 and set(json.loads(res.stdout)) >= {"bias", "hover_modes"}
    res = runner.invoke(app, ["rank", "--scheme", "wings", "--out", str(tmp_path / "b")])
    assert res.exit_code == 2 and "--scheme" in res.stderr
    assert not (tmp_path / "b").exists()


def test_derivatives_stability(tmp_path):
    out = tmp_path / "d"
    res = runner.invoke(app, ["derivatives", "--stability", "--json", "--out", str(out)])
    assert res.exit_code == 0
    d = json.loads(res.stdout)
    assert len(d["stability"]) == 6 and len(d["stability"][0]) == 6
    assert d["stability_columns"] == ["u", "v", "w", "p", "q", "r"]
    assert (out / "stability.csv").exists()
