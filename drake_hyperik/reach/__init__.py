"""Reachability maps and sweeps at scale, on Dask: ``hyperik reach``, ``hyperik sweep``, ``hyperik bench reach``.

* ``grid`` -- what a map covers (the scenario source, settings, grid, seeds);
* ``point`` -- one point solved and verified (what workers run);
* ``engine`` -- chunks on Dask or serially, streamed to Parquet, resumable;
* ``map`` -- plan, run and read a map; ``sweep`` -- scenarios x seeds x methods;
* ``pictures`` -- heat-map slices (PNG) and a 3-D view (HTML);
* ``commands`` -- the command-line entry points (run, print, draw);
* ``bench`` -- points per second serially and with 1 and 2 workers.
"""
