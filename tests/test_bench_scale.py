"""bench.scale runs end to end on a few targets and prints every workload's verdict (no timing asserted)."""

from drake_hyperik.bench._scale import bench_scale


def test_bench_scale_prints_a_verdict_per_workload(capsys):
    """A small bench_scale run prints 100 % verified success for the fast solver one [met]/[missed] (or [n/a] without peers) line per workload, and every W7 answer verified."""
    assert bench_scale(targets=20, batch_targets=250) == 0
    out = capsys.readouterr().out
    verdicts = [line for line in out.splitlines() if line.lstrip().startswith(("[met]", "[missed]", "[n/a]"))]
    labels = [v.split("]")[1].split()[0] for v in verdicts]
    w1 = ["W1", "W1"] if "[n/a] W1" not in out else ["W1"]  # two verdicts beside the peers, one line without
    assert labels == w1 + ["W1b", "W6", "W6", "W6", "W6", "W7", "W6"], labels
    fast_rows = [line for line in out.splitlines() if line.lstrip().startswith("solve_ik_fast (")]
    assert len(fast_rows) == 4 and all("100.0%" in row for row in fast_rows)
    sweep = out.split("W7 obstacles:")[1].splitlines()[2:7]
    assert [int(r.split()[0]) for r in sweep] == [1, 10, 50, 100, 200]
    assert all(r.split()[1].split("/")[0] == r.split()[1].split("/")[1] for r in sweep)  # every answer verified
