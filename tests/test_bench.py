"""The bench commands: every peer reported, targets never fail the process, verification does.

No timing is asserted: the benches print their times and targets.
"""

from __future__ import annotations

import numpy as np
import pytest

import drake_hyperik.bench._ik as bench_ik_module
from drake_hyperik.bench._ik import bench_ik
from drake_hyperik.bench._peer_models import PeerResult
from drake_hyperik.bench._peers import PEERS
from drake_hyperik.bench._targets import Check, Target, print_checks, print_targets
from drake_hyperik.errors import InputError

P = np.array([0.018, 0.018, 0.02])
_PEER_NAMES = {"rtb": "rtb ik_LM", "pinocchio": "pinocchio DLS", "tracik": "TRAC-IK"}


def test_bench_ik_refuses_fewer_than_one_target():
    """bench_ik with 0 targets raises InputError naming --targets."""
    with pytest.raises(InputError, match="--targets"):
        bench_ik(targets=0)


def test_bench_ik_reports_every_peer_and_every_target(capsys):
    """A small bench ik exits 0, prints each peer (configuration or install hint), the verified batch on the 9- and
    7-DOF arms beside Drake FK's own cost, and W1, W1b (5 us), W2 (2 ms) as met/missed."""
    assert bench_ik(targets=3, multistart_seeds=1) == 0
    out = capsys.readouterr().out
    for key in PEERS:
        name = _PEER_NAMES[key]
        assert f"  {name}: " in out or f"{name} (peer)" in out and "not installed: pip install -e '.[bench]'" in out
    for goal in ("W1:", "W1b:", "W2:"):
        line = next(ln for ln in out.splitlines() if goal in ln)
        assert line.lstrip().startswith(("[met]", "[missed]"))
    assert "[FAILED]" not in out
    batch = out.split("\nbatch, 3 targets")[1].split("\n\n")[0].splitlines()[1:]
    assert [b.split()[0] for b in batch] == ["9-DOF", "9-DOF", "7-DOF", "7-DOF"]
    assert all("3/3" in b and "alone: LM" in b for b in batch)
    assert ["this thread" in b for b in batch] == [
        False,
        True,
        False,
        True,
    ]  # the verifying thread's CPU, with a worker
    assert "W1b: batch <= 5 us per target" in out and "in <= 2 ms (multi-start lm" in out
    # auto, lm, snopt, ipopt, nelder-mead, solve_ik_fast; batch (arrays twice, list); 3 multi-starts; 7-DOF batch (twice)
    assert out.count("[verified]") == 14


def test_a_missing_peer_prints_the_install_hint(monkeypatch, capsys):
    """A peer that is not installed prints 'not installed: pip install -e '.[bench]'' and the bench still exits 0."""
    monkeypatch.setattr(
        bench_ik_module,
        "run_peer",
        lambda key, *a, **k: PeerResult(_PEER_NAMES[key], False, reason="ImportError: absent"),
    )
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


def test_paired_ratio_times_ours_and_the_peer_in_turn_on_every_chunk(monkeypatch, paper_model):
    """paired_ratio alternates ours and the peer chunk by chunk, pass after pass, one ratio per pair; None without
    the peer."""
    import drake_hyperik.bench._paired as paired

    calls = []

    def fake_peer(key, dh, P, starts, **options):
        calls.append(len(P))
        return PeerResult("fake peer", True, times_s=np.full(len(P), 1.0))

    monkeypatch.setattr(paired, "run_peer", fake_peer)
    Q = np.random.default_rng(0).uniform(-1, 1, (5, 9))
    targets = np.array([paper_model.tip_position(q) for q in Q])
    r = paired.paired_ratio(paper_model, None, targets, Q, seed=0, peer="rtb", peer_options={}, chunk=2, passes=2)
    assert calls == [2, 2, 1, 2, 2, 1] and len(r.ratios) == 6 and r.peer == "fake peer"
    assert all(0 < x < 1e-2 for x in r.ratios)  # ours: microseconds against the fake peer's second
    assert "median" in r.text() and "6 chunk ratios" in r.text()
    monkeypatch.setattr(paired, "run_peer", lambda *a, **k: PeerResult("fake peer", False, reason="absent"))
    assert paired.paired_ratio(paper_model, None, targets, Q, seed=0, peer="rtb", peer_options={}) is None
