"""W1's time ratio measured in pairs: ours and one peer on the same targets, chunk after chunk in turn.

On a shared machine the load moves while a benchmark runs: the rows of
``hyperik bench ik`` time our solvers first and the peers afterwards, so the
ratio of their medians also measures how the load changed in between (the
same code has printed 0.20 and 0.50 on two days).  Here the targets are cut
into chunks and, pass after pass, each chunk is solved by ours (``solve_ik``
with the default solver) and then at once by the peer; each pair of chunk
medians, a few milliseconds apart, sees nearly the same load, and the figure
is the median of the pairs' ratios (with their range).  Only the time is taken
from here: success is judged on the rows' runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, dh_table
from drake_hyperik.bench._peers import PEERS, run_peer
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik


@dataclasses.dataclass(frozen=True)
class PairedRatio:
    """Ratios ours / peer of the median time per target, one per (chunk, pass) pair.

    Attributes:
        peer: The peer's name.
        ratios: One per pair, in the order measured.
        chunk: Targets per chunk.
    """

    peer: str
    ratios: tuple[float, ...]
    chunk: int

    @property
    def median(self) -> float:
        return float(np.median(self.ratios))

    def text(self) -> str:
        r = self.ratios
        return (
            f"paired in turn: median {self.median:.2f} of {len(r)} chunk ratios "
            f"({self.chunk} targets each, range {min(r):.2f}-{max(r):.2f})"
        )


def paired_ratio(
    model,
    dh,
    P: np.ndarray,
    starts: np.ndarray,
    *,
    seed: int,
    peer: str,
    peer_options: dict,
    chunk: int = 100,
    passes: int = 2,
) -> PairedRatio | None:
    """Ours and peer ``peer`` (a ``bench._peers.PEERS`` key) in turn on chunks of the targets ``P`` from ``starts``.

    Args:
        model: Our model of the arm; ``dh``: the peers' description of it (``run_peer``).
        seed: Our restarts on target i take seed ``seed + i`` (as the rows).
        peer_options: The peer's options (as its row's).
        chunk: Targets per chunk; ``passes``: times every chunk is measured.

    Returns:
        The ratios, or None when the peer is not installed.
    """
    options = IkOptions()
    program = build_ik(model, options)
    solve_ik(model, P[0], options=options, program=program, seed=seed)  # warm-up: numba loads the kernel once
    ratios = []
    name = peer
    for _ in range(passes):
        for lo in range(0, len(P), chunk):
            idx = range(lo, min(lo + chunk, len(P)))
            ours = [
                solve_ik(model, P[i], options=options, program=program, seed=seed + i, q_seed=starts[i]).solve_time_s
                for i in idx
            ]
            r = run_peer(peer, dh, P[lo : idx.stop], starts[lo : idx.stop], **peer_options)
            if not r.available or r.times_s is None:
                return None
            name = r.name
            ratios.append(float(np.median(ours) / np.median(r.times_s)))
    return PairedRatio(name, tuple(ratios), chunk)


def peer_options(model, key: str, seed: int) -> dict:
    """Peer ``key``'s options in ``hyperik bench ik``: our accuracy, joint limits as ours, our seed (TRAC-IK's
    restarts take none)."""
    options: dict = {"tol_m": IkOptions().tolerance_m, "joint_limits": bool(model.arm.has_limits)}
    if key in ("rtb", "pinocchio"):
        options["seed"] = seed
    return options


def paired_w1(model, P: np.ndarray, starts: np.ndarray, peer_rows: list[tuple[str, float]], *, seed: int):
    """W1's ratio on the paper's arm against the fastest of ``peer_rows`` (``(name, median s)``), in pairs."""
    fastest = min(peer_rows, key=lambda r: r[1])[0]
    dh = dh_table(PAPER_ARM)
    key = next((k for k in PEERS if run_peer(k, dh, P[:0], starts[:0]).name in fastest), None)
    if key is None:
        return None
    return paired_ratio(model, dh, P, starts, seed=seed, peer=key, peer_options=peer_options(model, key, seed))
