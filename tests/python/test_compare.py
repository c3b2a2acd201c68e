"""`python -m backstep compare` on a tiny config: report.md, summary.json and every figure."""

from __future__ import annotations

import json
import re
import sys

import pytest

import backstep
from backstep.cli import main
from backstep.compare import load_comparison, run_comparison
from backstep.figures import FIGURES
from conftest import optional


def tiny_config(tmp_path, scenarios, controllers):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(
        "title: tiny\n"
        f"scenarios: [{scenarios / 'circular.yaml'}]\n"
        f"controllers: [{', '.join(controllers)}]\n"
        "gain_sets:\n"
        "  paper: {}\n"
        "  detuned: {controller.gains.k_y: 5, controller.gains.k_theta: 2, controller.gains.k_x: 1}\n"
        "overrides: {duration: 2.0}\n")
    return cfg


@pytest.mark.parametrize("jobs", [1, 2])
def test_compare_writes_report_and_figures(tmp_path, scenarios, capsys, jobs):
    controllers = backstep.controller_types()[:2]
    cfg = tiny_config(tmp_path, scenarios, controllers)
    out = tmp_path / "out"
    assert main(["compare", str(cfg), "--out", str(out), "--jobs", str(jobs)]) == 0
    assert "report.md" in capsys.readouterr().out
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Findings" in report and "## Settings" in report and "pos. IAE [m s]" in report
    for gs in ("paper", "detuned"):
        for stem, _ in FIGURES:
            png = out / "circular" / gs / f"{stem}.png"
            assert png.is_file() and png.stat().st_size > 10_000, png
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert f"circular/{gs}/{stem}.png" in report
    assert (out / "summary_iae.png").stat().st_size > 10_000 and "summary_iae.png" in report
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["runs"]) == 2 * len(controllers)
    for run in summary["runs"]:
        assert run["rows"] == 200 and run["metrics"]["duration_s"] == pytest.approx(2.0)
    for c in controllers:
        assert f"`{c}`" in report


def test_compare_config_errors(tmp_path, scenarios):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"scenarios: [{scenarios / 'circular.yaml'}]\ncontrollers: [nope]\n")
    with pytest.raises(backstep.ConfigError, match="nope"):
        load_comparison(str(bad))
    assert main(["compare", str(bad), "--out", str(tmp_path / "o")]) == 2


@pytest.mark.parametrize("where, text", [
    ("gain_sets.bad", "gain_sets:\n  bad: {controller.gains.k_yy: 3}\n"),
    ("overrides or --set", "overrides: {controller.gains.k_yy: 3}\n"),
])
def test_compare_override_errors_name_the_config_entry(tmp_path, scenarios, where, text):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\ncontrollers: [fixed]\n{text}")
    with pytest.raises(backstep.ConfigError) as e:
        run_comparison(load_comparison(str(bad)), str(tmp_path / "o"), jobs=1, figures=False, echo=lambda s: None,
                       html=False)
    # The config file and the entry the override came from (a path outside the working directory stays absolute).
    assert str(e.value).startswith(f"{bad}: {where}: controller.gains.k_yy: unknown key; did you mean "
                                   f"controller.gains.k_y?")


def test_paper_config_names_existing_files(repo):
    cfg = load_comparison(str(repo / "config" / "paper.yaml"))
    assert [s.display for s in cfg.scenarios if not s.extra] == [
        "scenarios/linear.yaml", "scenarios/sinusoidal.yaml", "scenarios/rectangular.yaml", "scenarios/circular.yaml"]
    assert cfg.controllers == list(backstep.controller_types())
    assert set(cfg.gain_sets) == {"paper", "detuned"}
    assert sorted(cfg.gain_sets["detuned"]) == ["controller.gains.k_theta=2", "controller.gains.k_x=1",
                                                "controller.gains.k_y=5"]


def test_run_command_writes_log_and_metrics(tmp_path, scenarios, capsys):
    out = tmp_path / "run"
    assert main(["run", str(scenarios / "linear.yaml"), "--set", "duration=1", "--out", str(out), "--figures"]) == 0
    assert "position IAE" in capsys.readouterr().out
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == backstep.log_column_names
    assert json.loads((out / "metrics.json").read_text())["metrics"]["duration_s"] == pytest.approx(1.0)
    assert (out / "fig1_path.png").stat().st_size > 10_000
    assert main(["run", str(scenarios / "linear.yaml"), "--controller", "nope", "--out", str(out)]) == 2
    assert "nope" in capsys.readouterr().err


def test_report_html_adds_a_page_and_changes_nothing_else(tmp_path, scenarios, capsys, monkeypatch):
    """report.html is one more file: report.md, summary.json and every PNG are the same bytes without
    it (--no-html), and without plotly compare says what to install and writes the rest."""
    optional("plotly", "report")
    cfg = tmp_path / "one.yaml"
    cfg.write_text(f"title: one\nscenarios: [{scenarios / 'circular.yaml'}]\ncontrollers: [fixed, adaptive-exact]\n"
                   "gain_sets: {paper: {}}\noverrides: {duration: 2.0}\n")

    def files(d):
        # The run's wall time (report.md's "in 2.4 s", summary.json's "seconds") is the one thing that may differ.
        def bytes_of(p):
            data = p.read_bytes()
            if p.name == "report.md":
                data = re.sub(rb" in [0-9.]+ s;", b" in _ s;", data, count=1)
            if p.name == "summary.json":
                data = re.sub(rb'"seconds": [0-9.e+-]+', b'"seconds": _', data, count=1)
            return data

        return {p.relative_to(d).as_posix(): bytes_of(p) for p in sorted(d.rglob("*")) if p.is_file()}

    with_html, without = tmp_path / "html", tmp_path / "plain"
    assert main(["compare", str(cfg), "--out", str(with_html), "--jobs", "1"]) == 0
    assert "interactive: " in capsys.readouterr().out
    assert main(["compare", str(cfg), "--out", str(without), "--jobs", "1", "--no-html"]) == 0
    assert "interactive: " not in capsys.readouterr().out
    a, b = files(with_html), files(without)
    assert set(a) - set(b) == {"report.html"} and set(b) <= set(a)
    assert len(b) == 1 + 1 + 1 + 7  # report.md, summary.json, summary_iae.png, the seven figures
    for name in b:
        assert a[name] == b[name], name

    monkeypatch.setitem(sys.modules, "plotly", None)  # import plotly raises ImportError
    missing = tmp_path / "missing"
    assert main(["compare", str(cfg), "--out", str(missing), "--jobs", "1"]) == 0
    assert "report.html skipped: plotly is not installed (pip install 'backstep[report]')" in capsys.readouterr().out
    assert set(files(missing)) == set(b)


def test_motions_section_from_the_runs(tmp_path, repo):
    """The motions section runs the core's controllers (the NMPC, planned in Python, is left out),
    and its converged column is the 1 cm / 1 degree test of the final true pose."""
    from backstep.report_motions import final_pose_error, motion_runs, motions_section

    path = str(repo / "config" / "motions" / "stop_at_pose.yaml")
    runs = motion_runs([path], ["fixed", "pure-pursuit", "nmpc"], [], str(tmp_path), figures=True, echo=lambda s: None)
    assert [r["controller"] for r in runs[0]["runs"]] == ["fixed", "pure-pursuit"]
    fixed, pursuit = runs[0]["runs"]
    assert fixed["converged"] and fixed["final_position_m"] < 0.01 and fixed["final_heading_deg"] < 1
    assert not pursuit["converged"]  # it stops within its goal tolerance, not at the goal heading
    assert (tmp_path / runs[0]["figure"]).stat().st_size > 10_000
    text = "\n".join(motions_section({"motions": runs}))
    assert "| `stop_at_pose` | fixed | yes |" in text and "| `stop_at_pose` | pure-pursuit | no |" in text
    assert motions_section({}) == []
    log = {"x": [0.0], "y": [0.0], "theta": [3.1], "x_r": [0.003], "y_r": [0.004], "theta_r": [-3.1]}
    err = final_pose_error(log)
    assert err["position_m"] == pytest.approx(0.005) and err["heading_deg"] == pytest.approx(360 - 2 * 177.6169, abs=1e-3)


def test_motions_entries_must_be_files(tmp_path, scenarios):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\nmotions: [nowhere.yaml]\n")
    with pytest.raises(backstep.ConfigError, match="motions: nowhere.yaml: no such file"):
        load_comparison(str(bad))
    bad.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\nmotions: 3\n")
    with pytest.raises(backstep.ConfigError, match="motions: expected a list"):
        load_comparison(str(bad))


def test_benchmark_section_from_the_runs(tmp_path, repo, scenarios):
    """compare's benchmark: key runs the generalisation study on the directory's paths and the
    comparison's own scenarios (family 'paper'), with the comparison's overrides, into report.md."""
    bench = tmp_path / "bench"
    bench.mkdir()
    for name in ("circle_r1_cw.yaml", "s_curve_1mps.yaml"):  # no waypoint file beside them
        (bench / name).write_text((repo / "config" / "benchmark" / name).read_text())
    (tmp_path / "robot.yaml").write_text((repo / "config" / "robot.yaml").read_text())  # their ../robot.yaml
    cfg = tmp_path / "cmp.yaml"
    cfg.write_text(f"scenarios: [{scenarios / 'circular.yaml'}]\ncontrollers: [fixed]\nbenchmark: bench\n"
                   "overrides: {duration: 4}\n")
    config = load_comparison(str(cfg))
    summary = run_comparison(config, str(tmp_path / "out"), jobs=1, figures=False)
    rows = summary["benchmark"]["rows"]
    # 3 scenarios x 2 gain sets x (fixed + 2 variants x 2 adaptive controllers)
    assert len(rows) == 3 * 2 * 5
    assert {r["family"] for r in rows} == {"circle", "s-curve", "paper"}
    fixed = [r for r in rows if r["controller"] == "fixed" and r["scenario"] == "circular" and r["gains"] == "paper"]
    assert fixed[0]["iae"] == pytest.approx(backstep.simulate(scenarios / "circular.yaml", "fixed",
                                                              {"duration": 4}).metrics["position_iae_m_s"])
    text = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "## Beyond the paper's four paths" in text and "`bench` in 2 families" in text
    for label in ("design set", "the paper's four", "adaptive-nn (normalised)", "| circle_r1_cw | circle |"):
        assert label in text, label


def test_benchmark_must_be_a_directory_of_scenarios(tmp_path, scenarios):
    bad = tmp_path / "bad.yaml"
    for value, message in (("nowhere", "benchmark: nowhere: no such directory"),
                           ("3", "benchmark: expected a directory"),
                           ("empty", "benchmark: empty: no .yaml scenario files")):
        (tmp_path / "empty").mkdir(exist_ok=True)
        bad.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\nbenchmark: {value}\n")
        with pytest.raises(backstep.ConfigError, match=message):
            load_comparison(str(bad))
    (tmp_path / "unlabelled").mkdir()
    (tmp_path / "unlabelled" / "a.yaml").write_text("duration: 1\n")
    bad.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\nbenchmark: unlabelled\n")
    with pytest.raises(backstep.ConfigError, match="benchmark: .*a.yaml: expected '# family: NAME'"):
        load_comparison(str(bad))
