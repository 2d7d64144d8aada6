"""bench ik --model: a user's arm benchmarked with every answer verified (no timing asserted)."""

from drake_hyperik.app._cli import main
from drake_hyperik.resources import urdf_dir


def test_bench_on_a_model_file_verifies_positions_and_poses(capsys):
    """`hyperik bench ik --model arm7_tool.urdf --tip-frame tool0` solves and verifies positions, poses and the batch."""
    code = main(
        [
            "bench",
            "ik",
            "--model",
            str(urdf_dir() / "arm7_tool.urdf"),
            "--tip-frame",
            "tool0",
            "--targets",
            "3",
            "--no-peer",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "drake snopt, positions" in out and "drake snopt, poses" in out
    assert "3/3" in out and "every claimed success of ours verifies" in out
    assert "alone: LM" in out and next(ln for ln in out.splitlines() if "W1b batch" in ln).startswith(
        ("[met]", "[missed]")
    )


def test_bench_model_flags_come_together(capsys):
    """--tip-frame without --model is refused with one error line."""
    assert main(["bench", "ik", "--tip-frame", "tool0"]) == 2
    err = capsys.readouterr().err
    assert "--model" in err and len(err.strip().splitlines()) == 1
