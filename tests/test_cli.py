"""The hyperik command line: JSON output, results on disk, and exit code 2 without traceback on bad input."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _hyperik(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "drake_hyperik.app._cli", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def test_ik_json_has_one_entry_per_target():
    """`hyperik ik --json` prints {"results": [...]} with the documented fields, one entry per target."""
    r = _hyperik("ik", "--target-mm", "18", "18", "20", "--target-mm", "200", "0", "0", "--json")
    assert r.returncode == 1  # the second target is out of reach
    out = json.loads(r.stdout)["results"]
    assert len(out) == 2
    for key in ("target_mm", "success", "q_rad", "tip_mm", "error_mm", "solve_time_s", "solver"):
        assert key in out[0]
    assert out[0]["success"] and out[0]["error_mm"] <= 1e-6
    assert not out[1]["success"] and out[1]["status"] == "unreachable"


def test_ik_multistart_from_the_command_line():
    """`--starts 10` returns ten distinct solutions."""
    r = _hyperik("ik", "--target-mm", "18", "18", "20", "--starts", "10", "--json")
    assert r.returncode == 0
    assert len(json.loads(r.stdout)["results"][0]["solutions"]) == 10


def test_ik_multistart_out_of_reach_says_why_and_json_stdout_is_json_alone():
    """A multi-start target beyond the reach is `unreachable` with its reason; with --json stdout holds only JSON."""
    r = _hyperik("ik", "--target-mm", "18", "18", "20", "--target-mm", "0", "0", "300", "--starts", "3", "--json")
    assert r.returncode == 1  # one target out of reach
    solved, far = json.loads(r.stdout)["results"]
    assert solved["success"] and len(solved["solutions"]) == 3
    assert far["status"] == "unreachable" and "beyond the arm's reach" in far["reason"] and far["seed"] == 1
    assert far["solutions"] == [] and "kernels ready" in r.stderr


def test_bad_scenario_exits_2_without_traceback(tmp_path):
    """A scenario with an unknown key fails with exit 2 and a one-line message naming file and field."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("arm: {modules: 4, lenght_mm: 3}\n")
    r = _hyperik("run", str(bad), "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr + r.stdout
    assert "bad.yaml" in r.stdout + r.stderr and "arm.lenght_mm" in r.stdout + r.stderr


def test_bad_module_count_exits_2():
    """`hyperik urdf --modules 0` is refused with exit 2."""
    r = _hyperik("urdf", "--modules", "0", "--out", "-")
    assert r.returncode == 2 and "modules" in r.stderr and "Traceback" not in r.stderr


def test_run_writes_results_plots_and_html(tmp_path):
    """`hyperik run` writes results.json, PNG plots and a self-contained HTML view per scenario."""
    sc = tmp_path / "mini.yaml"
    sc.write_text(
        "description: two targets, one out of reach\n"
        "targets_mm: [[18, 18, 20], [0, 0, 150]]\n"
        "solver: {name: snopt}\n"
        "multistart: {kind: multistart, starts: 4, local_solver: snopt, starts_sweep: [2, 4]}\n"
    )
    r = _hyperik("run", str(sc), "--out", str(tmp_path / "out"))
    assert r.returncode == 1, r.stderr  # one target is out of reach: exit 1, the other still solved
    d = tmp_path / "out" / "mini"
    res = json.loads((d / "results.json").read_text())
    assert [t["success"] for t in res["targets"]] == [True, False]
    assert res["targets"][1]["status"] == "unreachable"
    assert res["multistart"][0]["distinct_solutions"] == 4
    for png in ("configurations.png", "convergence.png", "multistart_0_basins.png", "converged_vs_starts.png"):
        assert (d / png).stat().st_size > 1000
    html = (d / "view.html").read_text()
    assert "<html" in html.lower() and len(html) > 10000
    assert "mini" in r.stdout  # the summary table


def test_no_plots_writes_results_and_csv_but_no_png(tmp_path):
    """`hyperik run --no-plots` writes results.json, the paths' CSV files and the page, and no PNG file at all."""
    sc = tmp_path / "mini.yaml"
    sc.write_text(
        "targets_mm: [[18, 18, 20]]\n"
        "paths: [{name: l, kind: line, points_mm: [[18, 18, 20], [20, 18, 20]], waypoints: 5}]\n"
    )
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html", "--no-plots") == 0
    d = tmp_path / "out" / "mini"
    res = json.loads((d / "results.json").read_text())
    assert res["targets"][0]["success"]
    files = res["paths"][0]["files"]
    assert files and not any(name.endswith(".png") for name in files.values())
    assert all((d / name).is_file() for name in files.values())
    assert not list((tmp_path / "out").rglob("*.png")) and (tmp_path / "out" / "index.html").is_file()


def _main(*args):
    from drake_hyperik.app._cli import main

    return main([str(a) for a in args])


def test_every_option_in_help_has_a_description_and_its_default(capsys):
    """Every option of every command's --help has a description and shows its default, and the exit codes."""
    import re

    import pytest

    for command in (["run"], ["ik"], ["urdf"], ["bench", "ik"], ["bench", "clutter"], ["bench", "paths"], ["compare"]):
        with pytest.raises(SystemExit) as e:
            _main(*command, "--help")
        assert e.value.code == 0
        text = capsys.readouterr().out
        assert "exit codes:" in text and re.search(r"\n  2 +bad input", text) and "130  interrupted" in text
        options = text.split("options:")[1].split("exit codes:")[0]
        blocks = re.split(r"\n  (?=-)", options)[1:]
        assert blocks, command
        for block in blocks:
            if block.startswith("-h, --help"):
                continue
            name, _, description = block.partition(" ")
            assert "(default:" in " ".join(block.split()), (command, name)
            assert len(description.split()) >= 3, (command, name)


def test_many_targets_print_progress_and_cap_the_plots(tmp_path, capsys, monkeypatch):
    """With more than 50 targets the run prints progress lines, not one line each, and draws at most 12 panels."""
    import numpy as np

    import drake_hyperik.report._plots as plots

    drawn = []
    real = plots.plot_configurations

    def spy(arm, configurations, out_file, **kw):
        drawn.append((len(list(configurations)), kw.get("total")))
        return real(arm, configurations, out_file, **kw)

    monkeypatch.setattr(plots, "plot_configurations", spy)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(60, 3))
    targets = (d / np.linalg.norm(d, axis=1)[:, None] * 30).round(3).tolist()
    sc = tmp_path / "many.yaml"
    sc.write_text(f"targets_mm: {targets}\nsolver: {{history: false}}\n")
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html") == 0
    out = capsys.readouterr().out
    assert "targets 50/60: " in out and "targets 60/60: 60 solved" in out
    assert "target [" not in out  # no per-target lines
    assert drawn == [(12, 60)]
    assert len(json.loads((tmp_path / "out" / "many" / "results.json").read_text())["targets"]) == 60


def test_results_json_is_written_before_the_plots(tmp_path, capsys, monkeypatch):
    """A failure while plotting (exit 3, one line) leaves every target's result in results.json, and no temp file."""
    import drake_hyperik.report._plots as plots

    def broken(*args, **kwargs):
        raise RuntimeError("plotting broke")

    monkeypatch.setattr(plots, "plot_configurations", broken)
    sc = tmp_path / "two.yaml"
    sc.write_text("targets_mm: [[18, 18, 20], [20, 10, 30]]\nsolver: {history: false}\n")
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html") == 3
    err = capsys.readouterr().err
    assert err.count("hyperik: error:") == 1 and "RuntimeError: plotting broke" in err and "Traceback" not in err
    d = tmp_path / "out" / "two"
    assert [t["success"] for t in json.loads((d / "results.json").read_text())["targets"]] == [True, True]
    assert "Traceback" in (d / "traceback.txt").read_text()
    assert sorted(p.name for p in d.iterdir()) == ["results.json", "traceback.txt"]


def test_ik_on_a_model_arm_goes_through_the_runners_self_collision_acceptance(tmp_path, capsys):
    """``hyperik ik --model`` gives the entries ``hyperik run`` gives for the same targets (self-collision on, 0.5 mm between links); ``--no-self-collision`` leaves it out."""
    from drake_hyperik.app._run import run_scenario
    from drake_hyperik.scenario._load import load_scenario

    urdf = ROOT / "urdf" / "snake_revolute_pairs.urdf"
    targets = [[80, 30, 20], [40, -60, -30]]
    (tmp_path / "s.yaml").write_text(
        f"arm: {{model: {urdf}, tip_frame: tool0}}\ntargets_mm: {targets}\n"
        "solver: {history: false, time_budget_s: 1.0}\nseed: 0\n"
    )
    ran = run_scenario(load_scenario(tmp_path / "s.yaml"), name="s", out_dir=tmp_path / "out", html=False)["targets"]
    capsys.readouterr()

    def ik(*flags):
        args = ["ik", "--model", urdf, "--tip-frame", "tool0", "--json", *flags]
        for t in targets:
            args += ["--target-mm", *t]
        assert _main(*args) == 0
        return json.loads(capsys.readouterr().out)["results"]

    def untimed(entry):
        return {k: v for k, v in entry.items() if "time" not in k}

    assert [untimed(e) for e in ik()] == [untimed(e) for e in ran]
    assert all(e["clearance_requested_mm"] == 0.5 and e["self_colliding_pairs"] == [] for e in ran)
    assert all("self_colliding_pairs" not in e for e in ik("--no-self-collision"))
