"""``hyperik bench clutter``: the scenes a run picks (``--scene``) and verdicts that judge only what ran."""

from __future__ import annotations

import pytest

from drake_hyperik.bench._clutter import PAPER_SCENES, SCENES, USER_SCENES, bench_clutter, select_scenes
from drake_hyperik.errors import InputError


def test_no_scene_named_runs_every_paper_and_user_scene():
    """Without names the run covers every paper scene and every user's-arm scene, in the benchmark's order."""
    assert select_scenes(None) == list(PAPER_SCENES + USER_SCENES) == list(SCENES)


def test_named_scenes_run_once_each_in_the_benchmark_order():
    """Named scenes run once each, in ``SCENES``' order whatever the order or repeats given."""
    assert select_scenes(["snake_cell", "fig17_frame", "snake_cell"]) == ["fig17_frame", "snake_cell"]


def test_an_unknown_scene_is_refused_naming_the_scenes():
    """A name that is not a benchmark scene raises InputError listing the scenes there are."""
    with pytest.raises(InputError, match="fig17_frame"):
        select_scenes(["fig99"])
    with pytest.raises(InputError, match="scene"):
        bench_clutter(seeds=1, scenes=["fig99"])


def test_one_scene_alone_is_timed_and_the_verdicts_say_they_judge_it_only(capsys):
    """A run of one paper scene prints its row alone, and its verdict lines name it as the scenes run, not every one."""
    assert bench_clutter(seeds=1, scenes=["fig12_three_spheres"]) == 0
    out = capsys.readouterr().out
    rows = [ln.split()[0] for ln in out.splitlines() if ln.split() and ln.split()[0] in SCENES]
    assert rows == ["fig12_three_spheres"]
    checked = [ln.split()[1].rstrip(":") for ln in out.splitlines() if ln.lstrip().startswith("[verified]")]
    assert checked == ["fig12_three_spheres"]
    assert "scenes run: fig12_three_spheres (of 9)" in out
    verdicts = [ln for ln in out.splitlines() if ln.lstrip().startswith(("[met]", "[missed]"))]
    assert any("the paper scenes run (fig12_three_spheres; not every paper scene)" in ln for ln in verdicts)
    assert not any("every paper scene:" in ln or "user's arm" in ln for ln in verdicts)
    assert any("(the scenes run)" in ln for ln in verdicts)


def test_a_scene_with_poses_prints_its_pose_row_with_the_stage_and_the_program(capsys):
    """snake_cell's pose is timed with the pose LM stage and by the program alone, and its verification line is printed."""
    assert bench_clutter(seeds=1, scenes=["snake_cell"]) == 0
    out = capsys.readouterr().out
    assert "6-D poses among obstacles" in out
    row = next(ln for ln in out.splitlines() if ln.startswith("snake_cell") and ln.split()[1] == "1")
    assert row.split()[3] == "1/1" and row.split()[5] != "nan"
    assert "[verified] snake_cell: 6-D poses among obstacles, every pose solved and verified: 1/1" in out
