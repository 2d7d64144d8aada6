"""Reachability and capability maps, base placement, sweeps on Dask: ``hyperik reach``, ``place``, ``sweep``.

* ``grid`` -- what a map covers (the scenario source, settings, grid, seeds);
* ``point`` -- one point solved and verified (what workers run);
* ``engine`` -- chunks on Dask or serially, streamed to Parquet, resumable;
* ``map`` -- plan, run and read a map; ``sweep`` -- scenarios x seeds x methods;
* ``pictures`` -- heat-map slices (PNG) and a 3-D view (HTML);
* ``commands`` -- the command-line entry points (run, print, draw);
* ``directions``, ``capability``, ``capmap`` -- capability maps: approach
  directions, one point along each of them (what workers run), plan/run/read;
* ``place`` -- base placement: candidate base poses scored by the tasks reached;
* ``bench`` -- points (and pairs) per second serially and with 1 and 2 workers.
"""
