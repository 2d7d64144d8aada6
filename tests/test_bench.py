"""The bench commands: every peer reported, targets never fail the process, verification does.

No timing is asserted: the benches print their times and targets.
"""

from __future__ import annotations

import json

import matplotlib.axes
import numpy as np
import pytest

from drake_hyperik.bench import ik as bench_ik_module
from drake_hyperik.bench.compare import compare_main, run_seed
from drake_hyperik.bench.ik import bench_ik
from drake_hyperik.bench.peer_models import PeerResult
from drake_hyperik.bench.peers import PEERS
from drake_hyperik.bench.targets import Check, Target, print_checks, print_targets
from drake_hyperik.errors import InputError
from drake_hyperik.ik.multistart import MultiStartOptions, multistart, starts_sweep
from drake_hyperik.report.plots import plot_starts_sweep
from drake_hyperik.resources import bundled_scenario

P = np.array([0.018, 0.018, 0.02])
_PEER_NAMES = {"rtb": "rtb ik_LM", "pinocchio": "pinocchio DLS", "tracik": "TRAC-IK"}


def test_bench_ik_refuses_fewer_than_one_target():
    """bench_ik with 0 targets raises InputError naming --targets."""
    with pytest.raises(InputError, match="--targets"):
        bench_ik(targets=0)


def test_bench_ik_reports_every_peer_and_every_target(capsys):
    """A small bench ik exits 0 and prints each peer (configuration or install hint) and W1, W1b, W2 as met/missed."""
    assert bench_ik(targets=3, multistart_seeds=1) == 0
    out = capsys.readouterr().out
    for key in PEERS:
        name = _PEER_NAMES[key]
        assert f"  {name}: " in out or f"{name} (peer)" in out and "not installed: pip install -e '.[bench]'" in out
    for goal in ("W1:", "W1b:", "W2:"):
        line = next(ln for ln in out.splitlines() if goal in ln)
        assert line.lstrip().startswith(("[met]", "[missed]"))
    assert "[FAILED]" not in out and out.count("[verified]") == 8  # lm, snopt, ipopt, nelder-mead, batch; 3 multi-starts


def test_a_missing_peer_prints_the_install_hint(monkeypatch, capsys):
    """A peer that is not installed prints 'not installed: pip install -e '.[bench]'' and the bench still exits 0."""
    monkeypatch.setattr(bench_ik_module, "run_peer",
                        lambda key, *a, **k: PeerResult(_PEER_NAMES[key], False, reason="ImportError: absent"))
    assert bench_ik(targets=2, multistart_seeds=1) == 0
    out = capsys.readouterr().out
    assert out.count("not installed: pip install -e '.[bench]'") == len(PEERS)
    assert "[missed] W1: " in out and "no peer ran" in out


def test_missed_targets_never_fail_and_failed_checks_do(capsys):
    """Targets print [met]/[missed] and return nothing; checks return 1 as soon as one failed."""
    assert print_targets([Target("fast", False, "9 ms"), Target("small", True, "1")]) is None
    assert print_checks([Check("a", True, "1/1")]) == 0
    assert print_checks([Check("a", True, "1/1"), Check("b", False, "0/1")]) == 1
    out = capsys.readouterr().out
    assert "[missed] fast: 9 ms" in out and "[met] small: 1" in out and "[FAILED] b: 0/1" in out


def test_compare_refuses_bad_seeds_and_missing_files(tmp_path):
    """compare raises InputError for --seeds 0 and for a file that does not exist, before solving."""
    with pytest.raises(InputError, match="--seeds"):
        compare_main([bundled_scenario("fig12_three_spheres")], seeds=0, out_dir=tmp_path)
    with pytest.raises(InputError, match="nope.yaml"):
        compare_main([bundled_scenario("fig12_three_spheres"), tmp_path / "nope.yaml"], seeds=1, out_dir=tmp_path)
    assert not (tmp_path / "compare.md").exists()


def test_compare_prints_progress_and_repeats_exactly(tmp_path, capsys):
    """compare prints one progress line per scene and method, and two runs agree on everything but times."""
    scene = bundled_scenario("fig12_three_spheres")
    runs = []
    for k in range(2):
        assert compare_main([scene], seeds=1, out_dir=tmp_path / str(k)) == 0
        rows = json.loads((tmp_path / str(k) / "compare.json").read_text())["rows"]
        runs.append([{f: v for f, v in r.items() if not f.endswith("_ms")} for r in rows])
    out = capsys.readouterr().out
    assert out.count("hyperik compare: fig12_three_spheres ") == 6
    assert runs[0] == runs[1]
    assert len({run_seed(s, i, 1500) for s in range(3) for i in range(1500)}) == 4500


def test_multistart_records_the_objective_before_polishing(paper_model):
    """Each start records f = D^2 at the local solver's answer before polishing, and each solution's is in the JSON."""
    r = multistart(paper_model, P, options=MultiStartOptions(starts=4, local_solver="nelder-mead"), seed=3)
    for rec in r.starts:
        assert rec.f_converged_mm2 is not None and rec.f_converged_mm2 >= rec.f_end_mm2
    assert r.converged_f_mm2() == [(s.error_before_polish_m * 1000) ** 2 for s in r.solutions]
    assert r.to_json()["converged_f_mm2"] == r.converged_f_mm2()
    assert max(r.converged_f_mm2()) > 1e-20  # Nelder-Mead stops well above the polished ~1e-25


def test_fig8_plots_the_objective_before_polishing(paper_model, tmp_path, monkeypatch):
    """The Fig. 8 plot draws each solution's converged f before polishing, not the polished value."""
    sweep = starts_sweep(paper_model, P, [3], options=MultiStartOptions(local_solver="nelder-mead"), seed=1)
    drawn = []
    original = matplotlib.axes.Axes.semilogy
    monkeypatch.setattr(matplotlib.axes.Axes, "semilogy",
                        lambda self, x, y, *a, **k: drawn.append(list(y)) or original(self, x, y, *a, **k))
    assert plot_starts_sweep(sweep, tmp_path / "fig8.png").exists()
    assert drawn == [sweep[3].converged_f_mm2()]
