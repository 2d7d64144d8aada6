"""The ``expect`` section: outcomes a scenario declares for its targets, poses and paths, checked at load."""

from __future__ import annotations

from drake_hyperik.errors import InputError

# What a target or pose may be declared to end as (its status); a path only "not_solved".
EXPECTED_OUTCOMES = ("infeasible", "unreachable", "not_solved")


def check_expect(sc) -> None:
    """Each ``expect[i]`` names one existing target, pose or path once, with an outcome it can have."""
    names = [p.name for p in sc.paths]
    seen: dict[tuple, int] = {}
    for i, e in enumerate(sc.expect):
        given = [k for k, v in (("target", e.target), ("pose", e.pose), ("path", e.path or None)) if v is not None]
        if len(given) != 1:
            raise InputError(
                f"expect[{i}]",
                {k: getattr(e, k) for k in given} or {},
                "must name exactly one of target (index into targets_mm), pose (index into poses) "
                "or path (a path's name)",
            )
        (key,) = given
        if key == "path":
            if e.path not in names:
                raise InputError(f"expect[{i}].path", e.path, f"is not the name of a path (paths: {names})")
            allowed: tuple[str, ...] = ("not_solved",)
        else:
            index, count = getattr(e, key), len(sc.targets_mm if key == "target" else sc.poses)
            if not 0 <= index < count:
                where = "targets_mm" if key == "target" else "poses"
                raise InputError(
                    f"expect[{i}].{key}",
                    index,
                    f"is not an index into {where} (0 to {count - 1})"
                    if count
                    else f"names a {key}, and the scenario has no {where}",
                )
            allowed = EXPECTED_OUTCOMES
        if e.outcome not in allowed:
            raise InputError(f"expect[{i}].outcome", e.outcome, f"is not one of {list(allowed)}")
        item = (key, getattr(e, key))
        if item in seen:
            raise InputError(f"expect[{i}]", f"{key}: {item[1]}", f"is declared twice (first in expect[{seen[item]}])")
        seen[item] = i
