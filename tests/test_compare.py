"""The formulations compared in clutter (bench.compare): refused before solving, repeatable, tables that say '-' for none."""

import json

import pytest

from drake_hyperik.bench._compare import (
    MethodStats,
    compare_main,
    format_table,
    run_seed,
    to_markdown,
)
from drake_hyperik.errors import InputError
from drake_hyperik.resources import bundled_scenario


def _row(**kw):
    base = dict(
        scene="s",
        method="constraint",
        solver="snopt",
        runs=4,
        verified=3,
        infeasible=1,
        median_ms=1.5,
        p95_ms=2.5,
        min_clearance_mm=0.5,
        median_displacement_deg=12.0,
        seeds=[0],
    )
    base.update(kw)
    return MethodStats(**base)


def test_tables_give_the_success_rate_and_a_dash_for_missing_figures():
    """A row without verified solutions shows '-' for clearance and displacement; the rate is verified/runs."""
    rows = [_row(), _row(solver="ipopt", verified=0, min_clearance_mm=None, median_displacement_deg=None)]
    text = format_table(rows)
    assert "3/4" in text and "75%" in text and "0/4" in text
    assert text.splitlines()[3].split()[-2:] == ["-", "-"]
    md = to_markdown(rows, seeds=1)
    assert md.count("\n| s |") == 2 and "s/snopt: 1" in md
    assert rows[0].to_json()["success_rate"] == pytest.approx(0.75)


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
