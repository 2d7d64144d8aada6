"""The run's page: every scenario's files linked and present, the paper's tables beside ours."""

import json
import re
from pathlib import Path

import numpy as np

from drake_hyperik.report._page import write_index
from drake_hyperik.report._paper import TABLE4, TABLE6, TABLE7, check_row


def test_paper_rows_land_on_their_targets_except_the_known_misprints():
    """Every printed row of Tables 4 and 7 lands within 0.05 mm of its target except row 4 of each."""
    for table in (TABLE4, TABLE7):
        lands = [check_row(r)["lands"] for r in table]
        assert lands == [True, True, True, False, True, True]


def test_table6_rows_reach_twice_the_printed_target():
    """Every printed row of Table 6 reaches (36, 36, 40) mm on 20 mm links: twice the printed (18, 18, 20)."""
    for row in TABLE6:
        assert np.allclose(check_row(row)["reaches_mm"], [36, 36, 40], atol=0.1)


def _fake_run(out: Path):
    (out / "table4_ik").mkdir(parents=True)
    targets = [
        {"target_mm": list(r.target_mm), "success": True, "q_deg": [1.5] * 9, "error_mm": 1e-13, "solve_time_s": 0.002}
        for r in TABLE4
    ]
    (out / "table4_ik" / "results.json").write_text(
        json.dumps({"description": "Table 4", "targets": targets, "elapsed_s": 0.1})
    )
    (out / "table4_ik" / "view.html").write_text("<html></html>")


def test_index_links_every_file_and_sets_the_paper_beside_ours(tmp_path):
    """index.html links each scenario's files (all exist), shows a refused one's reason and Table 4's values."""
    _fake_run(tmp_path)
    page = write_index(
        tmp_path,
        [
            {"name": "table4_ik", "status": "ok"},
            {"name": "bad", "status": "refused", "reason": "bad.yaml: field 'seed': -1"},
        ],
    )
    text = page.read_text()
    links = re.findall(r"href='([^'#][^']*)'", text)
    assert "table4_ik/view.html" in links and "table4_ik/results.json" in links
    assert all((tmp_path / link).exists() for link in links)
    assert "(18, 18, 20)" in text and "4.23e-10" in text  # paper's target and error beside ours
    assert "refused" in text and "field &#x27;seed&#x27;" in text
    assert "speed-up" in text and "<td>10</td>" in text  # the paper's ~10 s per IK beside ours


def test_a_run_writes_its_page_with_the_paper_tables_beside_ours(tmp_path):
    """A small `hyperik run` writes index.html linking every scenario's files, the paper's Tables 4, 6, 7 beside ours."""
    from drake_hyperik.app._cli import main
    from drake_hyperik.resources import bundled_scenario

    bad = tmp_path / "bad.yaml"
    bad.write_text("seed: -1\n")
    files = [str(bundled_scenario(n)) for n in ("table4_ik", "table6_multistart", "table7_global")] + [str(bad)]
    assert (
        main(["run", "--quick", "--no-plots", "--out", str(tmp_path / "out"), *files]) == 2
    )  # the bad file, the others ran
    text = (tmp_path / "out" / "index.html").read_text()
    links = re.findall(r"href='([^'#][^']*)'", text)
    for name in ("table4_ik", "table6_multistart", "table7_global"):
        assert f"{name}/results.json" in links and f"{name}/view.html" in links
    assert all((tmp_path / "out" / link).exists() for link in links)
    for row in (*TABLE4, *TABLE6, *TABLE7):
        assert f"{row.error_mm:.3g}" in text  # every printed error of Tables 4, 6 and 7
        assert ", ".join(f"{x:g}" for x in row.q_deg) in text  # and its printed angles, beside ours
    assert "Table 4" in text and "Table 6" in text and "Table 7" in text
    assert "refused" in text and "bad.yaml" in text
