"""What a reachability map covers: the scenario it maps, its settings and its grid of points.

* ``ScenarioSource`` -- a scenario file as workers receive it: its path and
  its text (and the text's SHA-256), never a Drake object; a worker loads it
  with ``load()``.  Results record the hash, so a changed file is a new map.
* ``ReachSettings`` -- the user's settings of a map (mm, counts), checked
  where they are defined; errors name the command-line flag.
* ``Grid`` -- the points: ``x0 + i * step`` for every axis, point index
  ``i + nx * (j + ny * k)`` (x fastest).  The default region is the arm's
  reach box about the shoulder (shoulder +- reach on x and y; on z from the
  base plane z = 0 -- the arm is mounted on it -- to the shoulder + reach),
  widened outward to whole multiples of the step so the grid goes through
  the origin.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from pathlib import Path
from typing import cast

import numpy as np

from drake_hyperik.arm._plant import as_arm
from drake_hyperik.errors import InputError
from drake_hyperik.units import M_TO_MM

MAX_POINTS = 10_000_000  # rows of one map (documented limit; about 2 GB of Parquet)


@dataclasses.dataclass(frozen=True)
class ScenarioSource:
    """A scenario file as sent to workers.

    Attributes:
        path: The file's resolved path (names it in errors; relative model
            files resolve against its folder).
        text: Its YAML text.
        sha256: SHA-256 of ``text`` (hex).
    """

    path: str
    text: str
    sha256: str

    @property
    def name(self) -> str:
        return Path(self.path).stem

    def load(self):
        """The checked ``Scenario``."""
        from drake_hyperik.scenario._load import load_scenario_text

        return load_scenario_text(self.text, file=self.path, base_dir=Path(self.path).parent)


def scenario_source(
    arg: str | Path, *, base_dir: str | Path | None = None, field: str = "SCENARIO", file: str | None = None
) -> ScenarioSource:
    """Read a scenario given as a path or as a bundled name (``fig12_three_spheres``).

    Args:
        arg: The path (relative to ``base_dir``, default the current folder)
            or bundled name.
        field, file: How errors name where ``arg`` came from.
    """
    from drake_hyperik.resources import bundled_scenario

    path = Path(base_dir or ".") / Path(arg)
    if not path.is_file():
        bundled = bundled_scenario(str(arg)) if "/" not in str(arg) and not str(arg).endswith(".yaml") else None
        if bundled is None or not bundled.is_file():
            raise InputError(
                field,
                str(arg),
                "is neither a scenario file nor a bundled scenario name (see scenarios/*.yaml)",
                file=file,
            )
        path = bundled
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(field, str(arg), f"cannot be read ({e})", file=file) from None
    return ScenarioSource(str(path.resolve()), text, hashlib.sha256(text.encode()).hexdigest())


def _finite(flag: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(flag, value, "must be a finite number")
    return float(value)


@dataclasses.dataclass(frozen=True)
class ReachSettings:
    """Settings of a reachability map (edge units: mm).

    Attributes:
        step_mm: Grid spacing (mm), > 0.
        region_mm: ``(x0, x1, y0, y1, z0, z1)`` (mm), lower <= upper; None:
            the default region (module docstring).
        starts: Further distinct solutions sought per point beyond the
            first: the LM stage (``reach._point``) runs ``LM_STARTS x (1 +
            starts)`` seeded starts, and ``n_solutions`` counts the distinct
            verified collision-free answers kept (at most 1 + starts); 0:
            the first verified solution only (``n_solutions`` null).
        seed: Seed of every random choice (default: the scenario's); point p
            uses the seeds ``SeedSequence([seed, p])`` generates, so results
            depend neither on the workers nor on the chunking.
        attempts: Most local solves of the fallback cluttered solve of a
            point the LM stages miss (and of the obstacle-free solve that
            decides ``reachable``).  Attempts, not wall time, bound the work,
            so a map does not depend on the machine's speed or load.
        chunk_points: Points per chunk (one Parquet file, one Dask task).
    """

    step_mm: float = 10.0
    region_mm: tuple[float, float, float, float, float, float] | None = None
    starts: int = 4
    seed: int | None = None
    attempts: int = 10
    chunk_points: int = 64

    def __post_init__(self):
        if not _finite("--step-mm", self.step_mm) > 0:
            raise InputError("--step-mm", self.step_mm, "must be > 0")
        if self.region_mm is not None:
            r = tuple(_finite("--region-mm", v) for v in self.region_mm)
            if len(r) != 6:
                raise InputError("--region-mm", list(self.region_mm), "needs six numbers: X0 X1 Y0 Y1 Z0 Z1 (mm)")
            for axis, lo, hi in zip("xyz", r[0::2], r[1::2]):
                if lo > hi:
                    raise InputError("--region-mm", list(r), f"has {axis}0 = {lo:g} above {axis}1 = {hi:g}")
            object.__setattr__(self, "region_mm", r)
        for flag, name, low in (
            ("--starts", "starts", 0),
            ("--attempts", "attempts", 1),
            ("--chunk-points", "chunk_points", 1),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise InputError(flag, v, f"must be an integer >= {low}")
        if self.starts > 1000:
            raise InputError("--starts", self.starts, "exceeds the limit of 1000 per point")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63
        ):
            raise InputError("--seed", self.seed, "must be an integer >= 0")


def default_region_mm(arm, step_mm: float) -> tuple[float, float, float, float, float, float]:
    """The arm's reach box about the shoulder, z >= 0, widened to multiples of ``step_mm``."""
    arm = as_arm(arm)
    s, r = arm.shoulder_m * M_TO_MM, arm.reach_m * M_TO_MM
    lo = np.array([s[0] - r, s[1] - r, max(0.0, s[2] - r)])
    hi = s + r
    lo = np.floor(lo / step_mm + 1e-9) * step_mm
    hi = np.ceil(hi / step_mm - 1e-9) * step_mm
    return cast(
        "tuple[float, float, float, float, float, float]", tuple(float(v) for pair in zip(lo, hi) for v in pair)
    )


@dataclasses.dataclass(frozen=True)
class Grid:
    """Points ``origin + (i, j, k) * step`` (mm), x fastest.

    Attributes:
        origin_mm: The first point (x0, y0, z0) (mm).
        step_mm: The spacing (mm).
        shape: ``(nx, ny, nz)``.
    """

    origin_mm: tuple[float, float, float]
    step_mm: float
    shape: tuple[int, int, int]

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1] * self.shape[2]

    def points_mm(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Points ``start .. stop - 1`` (mm), an (n, 3) array."""
        idx = np.arange(start, self.size if stop is None else stop)
        nx, ny, _ = self.shape
        ijk = np.stack([idx % nx, (idx // nx) % ny, idx // (nx * ny)], axis=1)
        return np.asarray(self.origin_mm) + ijk * self.step_mm


def build_grid(region_mm, step_mm: float) -> Grid:
    """The grid of ``region_mm`` = (x0, x1, y0, y1, z0, z1) at ``step_mm``; bounds included."""
    lo, hi = np.asarray(region_mm[0::2], dtype=float), np.asarray(region_mm[1::2], dtype=float)
    n = np.floor((hi - lo) / step_mm + 1e-9).astype(int) + 1
    grid = Grid(
        cast("tuple[float, float, float]", tuple(float(v) for v in lo)),
        float(step_mm),
        cast("tuple[int, int, int]", tuple(int(v) for v in n)),
    )
    if grid.size > MAX_POINTS:
        raise InputError(
            "--step-mm",
            step_mm,
            f"gives {grid.size:,} points over the region "
            f"{list(region_mm)} mm, above the limit of {MAX_POINTS:,}: take a larger step "
            "or a smaller --region-mm",
        )
    return grid


def point_seeds(seed: int, index: int) -> tuple[int, int]:
    """The seeds of point ``index``: (single solve, multi-start), from ``SeedSequence([seed, index])``."""
    a, b = np.random.SeedSequence([seed, index]).generate_state(2, dtype=np.uint32)
    return int(a), int(b)


# numpy's SeedSequence (O'Neill's seed_seq_fe, pool of 4 words), for entropy [seed, index] of one word each.
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715


def chunk_seeds(seed: int, start: int, stop: int) -> list[tuple[int, int]]:
    """``point_seeds(seed, index)`` of every index in ``start .. stop - 1``, all at once (uint32 arrays).

    The same mixing as ``SeedSequence([seed, index]).generate_state(2)`` on
    arrays of indices (uint32 arithmetic wraps as the sequence's does); a seed
    or an index beyond one 32-bit word goes through ``point_seeds`` itself.
    """
    if not (0 <= seed <= 0xFFFFFFFF and 0 <= start <= stop <= 0xFFFFFFFF):
        return [point_seeds(seed, i) for i in range(start, stop)]
    u = np.uint32
    with np.errstate(over="ignore"):
        h = u(_INIT_A)

        def hashmix(v):
            nonlocal h
            v = v ^ h
            h = h * u(_MULT_A)
            v = v * h
            return v ^ (v >> u(16))

        n = stop - start
        pool = [
            hashmix(np.full(n, seed, dtype=u)),
            hashmix(np.arange(start, stop, dtype=u)),
            hashmix(np.zeros(n, dtype=u)),
            hashmix(np.zeros(n, dtype=u)),
        ]
        for s in range(4):
            for d in range(4):
                if s != d:
                    r = u(_MIX_L) * pool[d] - u(_MIX_R) * hashmix(pool[s])
                    pool[d] = r ^ (r >> u(16))
        out, h = [], u(_INIT_B)
        for v in pool[:2]:
            v = v ^ h
            h = h * u(_MULT_B)
            v = v * h
            out.append(v ^ (v >> u(16)))
    return list(zip(out[0].tolist(), out[1].tolist()))
