"""What a run's exit code and its summary say: each target's and path's outcome against the scenario's ``expect``.

A target or path "as declared" ended as its scenario's ``expect`` entry says
(``scenario._schema.ExpectConfig``); a *surprise* is one not solved and not declared so, or
declared and ended otherwise (solved included).  Any surprise makes the run exit 1, and
the run's last lines name each with its reason (``surprise_lines``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

# Exit codes of app.run (repeated here so this module needs nothing from it).
_BAD_INPUT, _UNSOLVED = 2, 1
# Multi-start solution counts shown in a summary row.
_SHOWN = 12

SUMMARY_HEADER = (
    f"{'scenario':<28} {'targets':>7} {'solved':>6} {'as declared':>11} {'max err (mm)':>12} "
    f"{'median (ms)':>11}  {'time (s)':>8}  multi"
)


@dataclasses.dataclass
class FileRun:
    """One scenario file's run.

    Attributes:
        code: Its exit code.
        results: Its results (None if refused or failed).
        line: Its one error line, if refused or failed.
        surprises: The targets and paths not as declared (see ``surprises``).
        as_declared: How many targets and paths ended as declared.
    """

    code: int
    results: dict | None = None
    line: str = ""
    surprises: list = dataclasses.field(default_factory=list)
    as_declared: int = 0


def declared_outcomes(sc) -> dict:
    """A scenario's ``expect`` by what it names: ``("target", index into the results' targets)`` (poses
    come after ``targets_mm``) or ``("path", name)`` -> its ``ExpectConfig``."""
    out = {}
    for e in sc.expect:
        if e.path:
            out["path", e.path] = e
        else:
            out["target", e.target if e.target is not None else len(sc.targets_mm) + e.pose] = e
    return out


def _declared_reason(e, reason: str) -> str:
    return f"declared {e.outcome}" + (f": {e.why}" if e.why else "") + (f"; {reason}" if reason else "")


def surprises(res: dict, declared: dict | None = None) -> tuple[list[dict], int]:
    """``(surprises, as_declared)`` of one scenario's results.

    A surprise is ``{"what", "status", "reason"}`` of a target or path not solved and not
    declared, or declared and ending otherwise; a target's outcome is its ``status``, a path's
    ``not_solved`` when its redundancy-resolution answer is not a verified success.
    """
    declared = declared or {}
    found, as_declared = [], 0
    for i, t in enumerate(res["targets"]):
        e = declared.get(("target", i))
        status = t.get("status", "solved" if t.get("success") else "not_solved")
        if e is None and t.get("success"):
            continue
        if e is not None and status == e.outcome:
            as_declared += 1
            continue
        reason = t.get("reason") or ""
        found.append(
            {
                "what": f"target {i} {np.round(t.get('target_mm', []), 3).tolist()} mm",
                "status": status,
                "reason": _declared_reason(e, reason) if e is not None else reason,
            }
        )
    for p in res.get("paths", []):
        e = declared.get(("path", p.get("name")))
        rr = p.get("methods", {}).get("redundancy", {})
        ok = bool(rr.get("success", False))
        if e is None and ok:
            continue
        if e is not None and not ok:
            as_declared += 1
            continue
        reason = p.get("error") or rr.get("reason") or ""
        found.append(
            {
                "what": f"path {p.get('name')!r}",
                "status": "error" if "error" in p else rr.get("status", "not_solved"),
                "reason": _declared_reason(e, reason) if e is not None else reason,
            }
        )
    return found, as_declared


def summary_row(name: str, run: FileRun) -> str:
    """The scenario's line of the run's summary (``SUMMARY_HEADER``); a refused or failed file gets its reason."""
    res = run.results
    if res is None:
        state = "refused" if run.code == _BAD_INPUT else "failed"
        return f"{name:<28} {state}: {run.line.removeprefix('hyperik: error: ')}"
    targets = res["targets"]
    n_ok = sum(t["success"] for t in targets)
    errs = [t["error_mm"] for t in targets if t.get("success")]
    times = [t["solve_time_s"] for t in targets if "solve_time_s" in t]
    extra = ""
    if "paths" in res:
        ok_paths = sum(p.get("methods", {}).get("redundancy", {}).get("success", False) for p in res["paths"])
        extra = f"{ok_paths}/{len(res['paths'])} paths "
    if "multistart" in res:
        extra = ", ".join(f"{m['distinct_solutions']} sol." for m in res["multistart"][:_SHOWN])
    err = f"{max(errs):.2e}" if errs else "-"
    med = f"{float(np.median(times)) * 1000:.2f}" if times else "-"
    return (
        f"{name:<28} {len(targets):>7} {n_ok:>6} {run.as_declared:>11} {err:>12} {med:>11}  "
        f"{res['elapsed_s']:>8.2f}  {extra}"
    )


def surprise_lines(found: list[dict]) -> list[str]:
    """The run's last lines: each surprise (with its ``scenario``) and why; none when there is none."""
    if not found:
        return []
    return [f"\nnot solved, or not as declared ({len(found)}; exit code {_UNSOLVED} at least):"] + [
        f"  {s['scenario']}: {s['what']}: {s['status']}" + (f" ({s['reason']})" if s["reason"] else "") for s in found
    ]
