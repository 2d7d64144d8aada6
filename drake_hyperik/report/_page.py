"""The run's page: one self-contained ``index.html`` with every scenario and the paper beside ours.

``write_index`` reads each scenario's ``results.json`` from the run's folder and
writes a single HTML file that opens from disk with no server: the summary
table, per scenario its description, key numbers, its PNG figures inlined
(base64) and links to its 3-D views and files; a refused or failed scenario
appears with its reason.  Where the run holds the paper's scenarios, the
paper's Tables 4, 6 and 7 are set beside our answers (each printed row checked
by our forward kinematics, ``report._paper.check_row``) and every time the
paper reports beside ours, with the ratio.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import statistics
from collections.abc import Sequence
from pathlib import Path

from drake_hyperik.report._paper import (
    MISPRINTS,
    PAPER_TIMES_S,
    TABLE4,
    TABLE6,
    TABLE7,
    check_row,
)

_CSS = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}.bad{color:#b00}.ok{color:#070}.flag{background:#fff3cd}
img{max-width:48%;margin:4px;border:1px solid #ddd}section{border-top:2px solid #ddd;margin-top:2em}
code{background:#f5f5f5;padding:0 3px}"""


def _e(x) -> str:
    return html.escape(str(x))


def _fmt(x, spec=".3g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _load(out_dir: Path, name: str) -> dict | None:
    path = out_dir / name / "results.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _summary(entries, results) -> str:
    rows = [
        "<tr><th class=l>scenario</th><th class=l>status</th><th>targets solved</th><th>max error (mm)</th>"
        "<th>median IK (ms)</th><th>paths solved</th><th>time (s)</th></tr>"
    ]
    for entry in entries:
        name, res = entry["name"], results.get(entry["name"])
        status = entry.get("status", "ok")
        cls = "ok" if status == "ok" else "bad"
        if res is None:
            rows.append(
                f"<tr><td class=l><a href='#{_e(name)}'>{_e(name)}</a></td><td class='l {cls}'>{_e(status)}: "
                f"{_e(entry.get('reason', ''))}</td><td colspan=5></td></tr>"
            )
            continue
        targets = res.get("targets", [])
        ok = [t for t in targets if t.get("success")]
        errs = [t["error_mm"] for t in ok]
        times = [t["solve_time_s"] * 1000 for t in targets if "solve_time_s" in t]
        paths = res.get("paths", [])
        ok_paths = sum(p.get("methods", {}).get("redundancy", {}).get("success", False) for p in paths)
        rows.append(
            f"<tr><td class=l><a href='#{_e(name)}'>{_e(name)}</a></td><td class='l {cls}'>{_e(status)}</td>"
            f"<td>{len(ok)}/{len(targets)}</td><td>{_fmt(max(errs) if errs else None, '.2e')}</td>"
            f"<td>{_fmt(statistics.median(times) if times else None, '.2f')}</td>"
            f"<td>{f'{ok_paths}/{len(paths)}' if paths else '-'}</td><td>{_fmt(res.get('elapsed_s'), '.2f')}</td></tr>"
        )
    return "<table>" + "".join(rows) + "</table>"


def _paper_table(title: str, table, ours: Sequence[dict | None], note: str) -> str:
    head = (
        "<tr><th>#</th><th class=l>target (mm), paper</th><th class=l>paper's printed angles (deg)</th>"
        "<th class=l>paper's angles land at (mm, our FK)</th>"
        "<th>paper error (mm)</th><th class=l>our angles (deg)</th><th>our error (mm)</th></tr>"
    )
    rows = [head]
    for i, row in enumerate(table, 1):
        check = check_row(row)
        mine = ours[i - 1] if i - 1 < len(ours) else None
        flag = "" if check["lands"] else " class=flag"
        why = MISPRINTS.get(
            (title, i), "" if check["lands"] else f"misses the printed target by {check['miss_mm']:.1f} mm"
        )
        our_q = ", ".join(f"{x:.2f}" for x in mine["q_deg"]) if mine else "-"
        our_err = _fmt(mine["error_mm"], ".2e") if mine else "-"
        printed = ", ".join(f"{x:g}" for x in row.q_deg)
        rows.append(
            f"<tr{flag}><td>{i}</td><td class=l>{row.target_mm}</td><td class=l><small>{printed}</small></td>"
            f"<td class=l>{check['reaches_mm']}"
            f"{'<br><small>' + _e(why) + '</small>' if why else ''}</td><td>{row.error_mm:.3g}</td>"
            f"<td class=l><small>{our_q}</small></td><td>{our_err}</td></tr>"
        )
    return f"<h3>{_e(title)}</h3><p>{note}</p><table>" + "".join(rows) + "</table>"


def _paper_section(results: dict) -> str:
    parts = ["<h2 id=paper>The paper beside ours</h2>"]
    t4 = results.get("table4_ik")
    if t4:
        parts.append(
            _paper_table(
                "Table 4",
                TABLE4,
                t4.get("targets", []),
                "Nelder-Mead on Eq. (5); our error is recomputed by Drake FK after polishing.",
            )
        )
    t6 = results.get("table6_multistart")
    if t6 and t6.get("multistart"):
        ms = t6["multistart"][0]
        parts.append(
            _paper_table(
                "Table 6",
                TABLE6,
                ms.get("solutions", []),
                f"Multi-start at (18, 18, 20) mm: the paper finds 10 distinct solutions, we find "
                f"{ms.get('distinct_solutions')} (all verified). Every printed row of Table 6 lands "
                "at (36, 36, 40) mm on 20 mm links, twice the printed target: its angles solve "
                "(18, 18, 20) mm for 10 mm links (FK is linear in the link lengths).",
            )
        )
    t7 = results.get("table7_global")
    if t7 and t7.get("multistart"):
        best = [m.get("best") for m in t7["multistart"]]
        parts.append(
            _paper_table(
                "Table 7", TABLE7, best, "Global search (scatter search); ours: the best verified solution per target."
            )
        )
    parts.append(_times(results))
    return "".join(parts)


def _our_times(results: dict) -> dict[str, float | None]:
    def median_target(name):
        ts = [t["solve_time_s"] for t in (results.get(name) or {}).get("targets", []) if t.get("success")]
        return statistics.median(ts) if ts else None

    def path_time(name):
        for p in (results.get(name) or {}).get("paths", []):
            m = p.get("methods", {}).get("redundancy")
            if m and m.get("success"):
                return m["solve_time_s"]
        return None

    clutter = [
        t["solve_time_s"]
        for n, r in results.items()
        if r and r.get("obstacles") and not r.get("paths")
        for t in r.get("targets", [])
        if t.get("success")
    ]
    ms = ((results.get("table6_multistart") or {}).get("multistart") or [{}])[0]
    return {
        "one IK (Sect. 3.1, Nelder-Mead)": median_target("table4_ik"),
        "10 distinct solutions (Sect. 3.1.1, multi-start)": ms.get("elapsed_s"),
        "one path with redundancy resolution (Sect. 3.2)": path_time("fig09_line"),
        "one IK in clutter (Sect. 3.3, upper bound)": max(clutter) if clutter else None,
        "the Fig. 20 chamber path (Sect. 3.3)": path_time("fig20_chamber"),
    }


def _times(results: dict) -> str:
    rows = ["<tr><th class=l>what</th><th>paper (s)</th><th>ours (s)</th><th>speed-up</th></tr>"]
    for what, ours in _our_times(results).items():
        paper = PAPER_TIMES_S[what]
        ratio = f"{paper / ours:,.0f}x" if ours else "-"
        rows.append(
            f"<tr><td class=l>{_e(what)}</td><td>{paper:g}</td><td>{_fmt(ours, '.4f')}</td><td>{ratio}</td></tr>"
        )
    return (
        "<h3>Times</h3><p>The paper's MATLAB times (Intel Xeon E5, 3.5 GHz) beside ours from this run (in clutter: "
        "our slowest verified IK, since the paper gives an upper bound).</p><table>" + "".join(rows) + "</table>"
    )


def _figures(folder: Path) -> str:
    out = []
    for png in sorted(folder.glob("*.png")):
        data = base64.b64encode(png.read_bytes()).decode()
        out.append(f"<img alt='{_e(png.name)}' title='{_e(png.name)}' src='data:image/png;base64,{data}'>")
    return "".join(out)


def _arm_line(arm: dict, clutter: dict | None) -> str:
    """The arm in one line, with what stands in for its collision geometry (capsules) said plainly."""
    if not arm:
        return ""
    text = (
        f"Arm {_e(arm.get('name', ''))}: {arm.get('dof', '?')} DOF"
        + (f", model {_e(arm['model'])}" if arm.get("model") else "")
        + f", collision geometry: {_e(arm.get('collision', ''))}"
    )
    if clutter and clutter.get("self_collision"):
        pairs = clutter.get("self_collision_filtered_pairs") or []
        text += f"; self-collision on ({len(pairs)} pairs touching at the default configuration filtered)"
    cls = " class=bad" if arm.get("collision") == "capsules" or arm.get("notes") else ""
    notes = "".join(f"<br>{_e(n)}" for n in arm.get("notes", []))
    if arm.get("collision") == "capsules":
        notes += "<br>Links without usable collision geometry are capsules of the link radius."
    return f"<p{cls}>{text}{notes}</p>"


def _scenario_section(out_dir: Path, entry, res: dict | None) -> str:
    name = entry["name"]
    folder = out_dir / name
    parts = [f"<section id='{_e(name)}'><h2>{_e(name)}</h2>"]
    if res is None:
        parts.append(f"<p class=bad>{_e(entry.get('status', 'failed'))}: {_e(entry.get('reason', ''))}</p></section>")
        return "".join(parts)
    parts.append(f"<p>{_e(res.get('description', ''))}</p>")
    parts.append(_arm_line(res.get("arm", {}), res.get("clutter")))
    links = (
        [
            f"<a href='{_e(name)}/{_e(f.name)}'>{_e(f.name)}</a>"
            for f in sorted(folder.iterdir())
            if f.suffix in (".html", ".json", ".csv", ".md")
        ]
        if folder.is_dir()
        else []
    )
    if links:
        parts.append("<p>Files: " + " &middot; ".join(links) + "</p>")
    parts.append(_figures(folder) if folder.is_dir() else "")
    parts.append("</section>")
    return "".join(parts)


def write_index(out_dir: str | Path, entries: Sequence[dict], *, title: str = "hyperik run") -> Path:
    """Write ``out_dir/index.html`` for the run's scenarios (atomically); returns its path.

    Args:
        out_dir: The run's folder (one sub-folder per scenario).
        entries: Per scenario ``{"name", "status", "reason"}``; status ``ok``,
            ``failed`` (some target or path not solved) or ``refused`` (bad input).
        title: The page's title.
    """
    out_dir = Path(out_dir)
    results = {e["name"]: _load(out_dir, e["name"]) for e in entries}
    body = [f"<h1>{_e(title)}</h1>", _summary(entries, results)]
    if any(k in results and results[k] for k in ("table4_ik", "table6_multistart", "table7_global")):
        body.append(_paper_section(results))
    body.extend(_scenario_section(out_dir, e, results[e["name"]]) for e in entries)
    page = (
        f"<!doctype html><html><head><meta charset=utf-8><title>{_e(title)}</title><style>{_CSS}</style>"
        f"</head><body>{''.join(body)}</body></html>"
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / "index.html"
    tmp = target.with_suffix(".html.tmp")
    tmp.write_text(page, encoding="utf-8")
    os.replace(tmp, target)
    return target
