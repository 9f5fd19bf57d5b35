"""Sweep figures that fit the study: parameters in the units the file used, constant metrics
left out, the metrics of the sweep's own metrics (or its plots:), histograms, correlations and
statistics.csv for sampled sweeps, designs named by their values in the terminal."""

import json

import matplotlib
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import flapcli
from flapcli.cli import app
from flapcli.report.figures import close
from flapcli.report.sweep import ResultsCSV, plotted_metrics, sweep_figures
from flapcli.study.sweep import STATISTICS_COLUMNS, sample_statistics

from ..conftest import CONFIGS

matplotlib.use("Agg")
runner = CliRunner()


def _sweep(tmp_path, body: str, name="s"):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / f"{name}.yaml"
    f.write_text("vehicle: veh.yaml\n" + body)
    out = tmp_path / f"{name}-out"
    res = runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1"], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    return f, out, res.stdout


def _figs(f, out):
    spec = flapcli.load_sweep(f)
    df = ResultsCSV.read(out / "results.csv")
    stats = pd.read_csv(out / "statistics.csv") if (out / "statistics.csv").exists() else None
    return spec, df, dict(sweep_figures(df, spec, stats))


def test_axes_in_the_units_the_file_used(tmp_path):
    f, out, _ = _sweep(
        tmp_path, "parameters:\n  wing.alpha: {start: 20 deg, stop: 70 deg, num: 6}\nmetrics: [derivatives]\n"
    )
    _, _, figs = _figs(f, out)
    fig = figs["metrics_vs_wing_alpha"]
    ax = fig.axes[-1]
    assert ax.get_xlabel() == r"hinge angle $\alpha$ [deg]"
    x = ax.get_lines()[0].get_xdata()
    assert np.allclose(sorted(x), np.linspace(20, 70, 6))  # degrees, not radians
    assert any(a.get_ylabel() == "hover frequency [Hz]" for a in fig.axes)
    for fig in figs.values():
        close(fig)
    f, out, _ = _sweep(
        tmp_path,
        "parameters:\n  wing.length: {values: [12 mm, 15 mm]}\n  mass: {values: [0.08 g, 0.1 g]}\n"
        "metrics: [power]\n",
        "two",
    )
    _, _, figs = _figs(f, out)
    ax = figs["heatmap_hover_power_W"].axes[0]
    assert ax.get_xlabel() == "wing length $R$ [mm]" and ax.get_ylabel() == "mass $m$ [g]"
    assert ax.get_xlim()[0] > 10 and ax.get_xlim()[1] < 17 and 0.06 < ax.get_ylim()[0] < 0.08
    for fig in figs.values():
        close(fig)


def test_constant_metrics_are_left_out_and_plots_pick_the_metrics(tmp_path):
    body = (
        "parameters:\n  wing.length: {values: [12 mm, 15 mm, 18 mm]}\n  wing.chord: {values: [3 mm, 4 mm]}\n"
    )
    f, out, text = _sweep(tmp_path, body + "metrics: [rank, power]\n")
    summary = json.loads((out / "summary.json").read_text())
    # rank_bias is 6 everywhere and attainable_Fy_N constant to 4e-13: nothing to draw
    assert {"rank_bias", "attainable_Fy_N"} <= set(summary["constant_metrics"])
    assert "rank_bias" not in summary["plotted_metrics"]
    assert not (out / "heatmap_rank_bias.png").exists() and (out / "heatmap_hover_power_W.png").exists()
    assert "constant over the designs (not drawn): rank_bias" in " ".join(text.split())
    names = {p.stem for p in out.glob("heatmap_*.png")}
    assert "heatmap_hover_frequency_hz" not in names  # a derivatives column; not this sweep's metrics
    spec, df, figs = _figs(f, out)
    for fig in figs.values():
        cb = fig.axes[-1]  # the colour bar: the metric varies by more than round-off
        lo, hi = cb.get_ylim()
        assert hi - lo > 1e-9 * max(abs(lo), abs(hi))
        assert cb.yaxis.get_offset_text().get_text() == ""
        close(fig)
    f, out, _ = _sweep(tmp_path, body + "metrics: [rank, power]\nplots: [reynolds_number]\n", "picked")
    assert sorted(p.name for p in out.glob("*.png")) == ["heatmap_reynolds_number.png"]


def test_sampled_sweep_statistics_histograms_correlations(tmp_path):
    body = (
        "design: lhs\nsamples: 40\nseed: 3\nparameters:\n"
        "  mass: {distribution: normal, mean: 90 mg, std: 4 mg}\n  wing.length: {low: 13 mm, high: 17 mm}\n"
        "metrics: [derivatives, power]\n"
    )
    f, out, text = _sweep(tmp_path, body)
    stats = pd.read_csv(out / "statistics.csv")
    assert list(stats.columns) == [*STATISTICS_COLUMNS, "corr_mass", "corr_wing.length"]
    df = ResultsCSV.read(out / "results.csv")
    v = df["hover_power_W"].to_numpy(float)
    row = stats[stats["quantity"] == "hover_power_W"].iloc[0]
    assert row["mean"] == pytest.approx(v.mean()) and row["std"] == pytest.approx(v.std(ddof=1))
    assert row["p5"] == pytest.approx(np.percentile(v, 5)) and row["p95"] == pytest.approx(
        np.percentile(v, 95)
    )
    assert row["corr_wing.length"] == pytest.approx(np.corrcoef(v, df["wing.length"])[0, 1])
    assert set(stats["kind"]) == {"parameter", "metric"}
    spec, df, figs = _figs(f, out)
    assert {"histograms", "correlations", "scatter"} <= set(figs)
    metrics, _ = plotted_metrics(spec, df)
    hist = figs["histograms"]
    for ax, m in zip(hist.axes, metrics, strict=False):
        st = stats[stats["quantity"] == m].iloc[0]
        f_ = 1e3 if m == "hover_power_W" else None
        xs = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if len(ln.get_xdata()) == 2)
        assert len(xs) >= 6  # mean, mean -/+ sigma, 5, 50, 95 %
        assert "mean" in ax.get_title() and "σ" in ax.get_title() and "5 / 50 / 95 %" in ax.get_title()
        if f_:
            assert any(abs(x - st["mean"] * f_) < 1e-9 for x in xs)
    corr = figs["correlations"].axes[0].get_images()[0].get_array()
    expect = [[stats[stats["quantity"] == m].iloc[0][f"corr_{p}"] for p in spec.paths] for m in metrics]
    assert np.allclose(np.asarray(corr), expect, equal_nan=True)
    for fig in figs.values():
        close(fig)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["statistics"] and "min_parameters" in summary["best_worst"][0]
    # the terminal: designs named by their parameter values, no hashes, smallest/largest not best/worst
    flat = " ".join(text.split())
    assert "designs named by mass [mg], wing.length [mm]" in flat
    assert "smallest and largest" in flat and "best" not in flat
    assert not any(r["min_design"] in text for r in summary["best_worst"])
    assert " mg, " in text and "statistics over the 40 designs" in flat
    for line in text.splitlines():
        assert len(line) <= 80
    # one line per extreme: each value and the design it is at on the same line, whole
    for which in ("min", "max"):
        lines = [ln for ln in text.splitlines() if f" {which} " in ln and " mg, " in ln]
        assert len(lines) == len(summary["plotted_metrics"])


def test_ties_are_broken_by_the_lowest_parameter_values():
    """A metric that does not depend on a parameter ties across it: the extreme is named by
    the design with that parameter's lowest value (not whichever came first) and counted."""
    import pandas as pd

    from flapcli.study.sweep import summarize

    df = pd.DataFrame(
        {
            "design_id": ["d3", "d1", "d2", "d0"],
            "status": ["ok"] * 4,
            "wing.length": [0.02, 0.01, 0.02, 0.01],
            "wing.chord": [0.005, 0.005, 0.003, 0.003],
            "m": [2.0, 1.0, 2.0, 1.0],  # depends on the length only
        }
    )
    (row,) = summarize(df, ["m"], ["wing.length", "wing.chord"])
    assert row["min_ties"] == 2 and row["max_ties"] == 2
    assert row["min_parameters"] == {"wing.length": 0.01, "wing.chord": 0.003}
    assert row["max_parameters"] == {"wing.length": 0.02, "wing.chord": 0.003}
    df.loc[df["design_id"] == "d3", "m"] = 2.5  # no tie: the one design
    (row,) = summarize(df, ["m"], ["wing.length", "wing.chord"])
    assert row["max_ties"] == 1 and row["max_design"] == "d3"


def test_sample_statistics_of_a_constant_quantity_has_no_correlation():
    df = pd.DataFrame({"status": ["ok"] * 5, "p": [1.0, 2, 3, 4, 5], "c": [7.0] * 5, "y": [2.0, 4, 6, 8, 11]})
    st = sample_statistics(df, ["p"], ["c", "y"])
    assert np.isnan(st.loc[st["quantity"] == "c", "corr_p"].iloc[0])
    assert st.loc[st["quantity"] == "y", "corr_p"].iloc[0] > 0.99


def _honest(fig):
    fig.canvas.draw()
    for ax in fig.axes:
        for lo, hi in (ax.get_xlim(), ax.get_ylim()):
            assert hi - lo >= 1e-9 * max(abs(lo), abs(hi))
        for axis in (ax.xaxis, ax.yaxis):
            assert "+" not in axis.get_offset_text().get_text()  # no offset; a 1e-10 multiplier may stay


def test_main_effects_and_sobol_scatter_in_file_units(tmp_path):
    f, out, _ = _sweep(
        tmp_path,
        "parameters:\n  wing.length: {values: [12 mm, 15 mm]}\n  wing.chord: {values: [3 mm, 4 mm]}\n"
        "  mass: {values: [80 mg, 100 mg]}\nmetrics: [power]\nplots: [hover_power_W]\n",
    )
    _, _, figs = _figs(f, out)
    fig = figs["main_effects"]
    assert [a.get_xlabel() for a in fig.axes] == [
        "wing length $R$ [mm]",
        "wing chord $c$ [mm]",
        "mass $m$ [mg]",
    ]
    assert fig.axes[0].get_ylabel() == "hover power [mW]"
    assert np.allclose(sorted(fig.axes[2].get_lines()[0].get_xdata()), [80, 100])
    _honest(fig)
    close(fig)
    f, out, _ = _sweep(
        tmp_path,
        "design: sobol\nsamples: 8\nparameters:\n  wing.length: {low: 14 mm, high: 16 mm}\n"
        "  wing.alpha: {low: 40 deg, high: 50 deg}\nmetrics: [power]\nplots: [hover_power_W]\n",
        "sobol",
    )
    _, _, figs = _figs(f, out)
    fig = figs["scatter"]
    assert [a.get_xlabel() for a in fig.axes] == ["wing length $R$ [mm]", r"hinge angle $\alpha$ [deg]"]
    x = fig.axes[1].get_lines()[0].get_xdata()
    assert 40 <= x.min() and x.max() <= 50  # degrees
    _honest(fig)
    for fig in figs.values():
        close(fig)
