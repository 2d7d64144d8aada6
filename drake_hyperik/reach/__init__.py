"""Reachability and capability maps, base placement, on Dask: the public API of ``hyperik reach`` and ``place``.

Implementation modules (private by name):

* ``_grid`` -- what a map covers (the scenario source, settings, grid, seeds);
* ``_point`` -- a chunk's points solved and verified (what workers run); ``_rows`` their statuses and columns;
* ``_engine`` -- chunks on Dask or serially, streamed to Parquet, resumable;
* ``_map`` -- plan, run and read a map; ``_sweep`` -- scenarios x seeds x methods;
* ``_pictures`` -- heat-map slices (PNG) and a 3-D view (HTML);
* ``_commands`` -- the command-line entry points (run, print, draw);
* ``_directions``, ``_capability``, ``_capmap`` -- capability maps: approach
  directions, one point along each of them (what workers run), plan/run/read;
* ``_place``, ``_place_tasks`` -- base placement: candidate base poses scored by the tasks reached;
* ``_bench`` -- points (and pairs) per second serially and with 1 and 2 workers.
"""

from drake_hyperik.reach._capmap import CapabilitySettings, map_capability, read_capability, summarize_capability
from drake_hyperik.reach._commands import reach_main
from drake_hyperik.reach._directions import DirectionSettings, read_directions
from drake_hyperik.reach._grid import ReachSettings, ScenarioSource, scenario_source
from drake_hyperik.reach._map import map_reach, read_map, summarize
from drake_hyperik.reach._pictures import capability_html, map_html, plot_index_slices, plot_slices
from drake_hyperik.reach._place import (
    PlaceSettings,
    plot_place,
    ranked,
    ranking_table,
    read_place,
    run_place,
    write_best,
)
from drake_hyperik.reach._place_tasks import TaskSet, load_tasks
from drake_hyperik.reach._rows import STATUSES

__all__ = [
    # reachability maps
    "ScenarioSource",
    "scenario_source",
    "ReachSettings",
    "STATUSES",
    "map_reach",
    "read_map",
    "summarize",
    "plot_slices",
    "map_html",
    "reach_main",
    # capability maps
    "DirectionSettings",
    "CapabilitySettings",
    "map_capability",
    "read_capability",
    "read_directions",
    "summarize_capability",
    "plot_index_slices",
    "capability_html",
    # base placement
    "TaskSet",
    "load_tasks",
    "PlaceSettings",
    "run_place",
    "read_place",
    "ranked",
    "ranking_table",
    "write_best",
    "plot_place",
]
