"""The rows of a reachability map: each point's status and its columns (the Parquet schema of a map's chunks)."""

from __future__ import annotations

import pyarrow as pa

STATUSES = {
    "solved": "a verified collision-free solution",
    "blocked": "reachable without the obstacles, but no verified collision-free solution found",
    "infeasible": "the target lies inside a solid (or within the scenario's clearance of one)",
    "unreachable": "outside the reach ball about the shoulder (no configuration reaches farther)",
    "not_solved": "inside the reach ball, but no verified solution even without the obstacles",
    "error": "the solve raised an error (the reason column says which)",
}

MAP_SCHEMA = pa.schema(
    [
        ("point", pa.int64()),  # index in the grid, x fastest
        ("x_mm", pa.float64()),
        ("y_mm", pa.float64()),
        ("z_mm", pa.float64()),
        ("status", pa.string()),  # one of STATUSES
        ("reachable", pa.bool_()),  # a verified solution ignoring the obstacles exists
        ("collision_free", pa.bool_()),  # a verified collision-free solution exists
        ("n_solutions", pa.int32()),  # distinct verified collision-free solutions kept (at most 1 + starts;
        #                               null: starts = 0)
        ("clearance_mm", pa.float64()),  # least link-solid distance of the best solution (null: none/no obstacles)
        ("error_mm", pa.float64()),  # position error of the best solution by Drake FK (null: none)
        ("q_rad", pa.list_(pa.float64())),  # joints of the best solution (null: none)
        ("stage", pa.string()),  # what found the best solution: lm, lm_directions or clutter (null: none)
        ("reason", pa.string()),  # why not solved ("" when solved)
        ("seed_solve", pa.int64()),  # seed of the first LM_STARTS starts and of the fallback solves
        ("seed_multistart", pa.int64()),  # seed of the other starts (null: starts = 0)
        ("time_s", pa.float64()),  # wall time of the point: its share of the chunk's LM calls plus its own checks
        #                            and fallback (the only column that varies run to run)
    ]
)
