"""The hyperik command line: JSON output, results on disk, and exit code 2 without traceback on bad input."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _hyperik(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "drake_hyperik.app.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def test_ik_json_has_one_entry_per_target():
    """`hyperik ik --json` prints {"results": [...]} with the documented fields, one entry per target."""
    r = _hyperik("ik", "--target-mm", "18", "18", "20", "--target-mm", "200", "0", "0", "--json")
    assert r.returncode == 1  # the second target is out of reach
    out = json.loads(r.stdout)["results"]
    assert len(out) == 2
    for key in ("target_mm", "success", "q_rad", "ee_mm", "error_mm", "solve_time_s", "solver"):
        assert key in out[0]
    assert out[0]["success"] and out[0]["error_mm"] <= 1e-6
    assert not out[1]["success"] and out[1]["status"] == "unreachable"


def test_ik_multistart_from_the_command_line():
    """`--starts 10` returns ten distinct solutions."""
    r = _hyperik("ik", "--target-mm", "18", "18", "20", "--starts", "10", "--json")
    assert r.returncode == 0
    assert len(json.loads(r.stdout)["results"][0]["solutions"]) == 10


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
        "solver: {method: snopt}\n"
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
