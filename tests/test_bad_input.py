"""Bad input, one row per case: exit 2, one "hyperik: error:" line naming file, field and value, no traceback.

Every row runs ``drake_hyperik.app._cli.main`` in-process (no subprocess) on a
scenario text or on command-line arguments; none of them solves anything, so
the table stays fast.
"""

import json
import warnings

import pytest

from drake_hyperik.app._cli import main
from drake_hyperik.scenario._load import load_scenario_text

# A 700-byte file whose aliases expand to 9**8 (43 million) values.
ALIAS_BOMB = "a: &a [1,1,1,1,1,1,1,1,1]\n" + "".join(
    f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefg", "bcdefgh")
)
LINE = "kind: line, points_mm: [[18, 18, 20], [20, 18, 20]]"
SPHERE = "{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}"

# (id, scenario YAML (str) or bytes, substrings of the one error line after "bad.yaml: ")
SCENARIO_CASES = [
    ("empty file", "", ["is empty"]),
    ("only a comment", "# nothing\n", ["is empty"]),
    ("not UTF-8", b"arm: {modules: \xff}\n", ["is not UTF-8", "byte 15"]),
    ("syntax error", "arm: {modules: 4\n", ["is not valid YAML at line 2, column 1"]),
    ("tab indentation", "arm:\n\tmodules: 4\n", ["is not valid YAML at line 2", "a tab; YAML indents with spaces"]),
    ("duplicate key", "seed: 1\nseed: 2\n", ["line 2", "'seed' is given twice"]),
    ("python tag", "seed: !!python/object:os.system 1\n", ["line 1, column 7", "constructor"]),
    ("alias bomb", ALIAS_BOMB, ["expands to more than 2,000,000 values"]),
    ("deep nesting", "targets_mm: " + "[" * 200 + "]" * 200, ["nests deeper than 32 levels"]),
    ("a list, not a mapping", "[1, 2]", ["holds a list, not a mapping of scenario fields"]),
    ("unknown key", "arm: {modules: 4, lenght_mm: 3}", ["field 'arm.lenght_mm'", "3", "unknown key"]),
    ("string for a number", "solver: {time_budget_s: fast}", ["field 'solver.time_budget_s'", "'fast'"]),
    ("nan", "targets_mm: [[1, .nan, 2]]", ["field 'targets_mm[0][1]'", "nan", "finite"]),
    ("huge target", "targets_mm: [[1.0e+308, 0, 0]]", ["field 'targets_mm[0][0]'", "1e+308", "out of range"]),
    ("huge link length", "arm: {link_lengths_mm: [1.0e+308]}", ["field 'arm.link_lengths_mm[0]'", "1e+308"]),
    ("huge link radius", "arm: {link_radius_mm: 1.0e+308}", ["field 'arm.link_radius_mm'", "1e+308"]),
    (
        "huge obstacle position",
        "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [1.0e+308, 0, 0]}]",
        ["field 'obstacles[0].position_mm[0]'", "1e+308"],
    ),
    (
        "huge obstacle radius",
        "obstacles: [{name: s, kind: sphere, radius_mm: 1.0e+308}]",
        ["field 'obstacles[0].radius_mm'", "1e+308"],
    ),
    (
        "obstacle over the size limit",
        "obstacles: [{name: s, kind: sphere, radius_mm: 100000, position_mm: [0, 0, 0]}]",
        ["field 'obstacles[0].radius_mm'", "100000.0", "obstacle size limit"],
    ),
    (
        "huge path radius",
        "paths: [{name: c, kind: circle, centre_mm: [0, 0, 50], radius_mm: 1.0e+308}]",
        ["field 'paths[0].radius_mm'", "1e+308"],
    ),
    (
        "huge home_deg",
        f"paths: [{{name: l, {LINE}, home_deg: [1.0e+308, 0, 0, 0, 0, 0, 0, 0, 0]}}]",
        ["field 'paths[0].home_deg[0]'", "1e+308"],
    ),
    ("huge approach axis", "solver: {approach_axis: [1.0e+308, 0, 0]}", ["field 'solver.approach_axis[0]'", "1e+308"]),
    ("huge integer", "seed: 100000000000000000000000000", ["field 'seed'", "out of range"]),
    ("negative seed", "seed: -1", ["field 'seed'", "-1", ">= 0"]),
    ("10,000 modules", "arm: {modules: 10000}", ["field 'arm.modules'", "10000", "100"]),
    (
        "10,000,000 waypoints",
        f"paths: [{{name: l, {LINE}, waypoints: 10000000}}]",
        ["field 'paths[0].waypoints'", "10000000", "limit of 100,000"],
    ),
    ("too many starts", "multistart: {kind: multistart, starts: 100000}", ["field 'multistart.starts'", "10,000"]),
    (
        "lower limit above upper",
        "arm: {modules: 1, q_lower_deg: [10, 0, 0], q_upper_deg: [0, 10, 10]}",
        ["field 'arm.q_lower_deg[0]'", "10.0", "above arm.q_upper_deg[0] = 0.0"],
    ),
    (
        "negative length",
        "arm: {link_lengths_mm: [20, -1, 20, 20, 20]}",
        ["field 'arm.link_lengths_mm[1]'", "-1.0", "> 0"],
    ),
    ("zero tolerance (mm)", "solver: {tolerance_mm: 0}", ["field 'solver.tolerance_mm'", "0.0"]),
    (
        "approach angle in degrees",
        "solver: {approach_axis: [0, 0, 1], approach_angle_deg: 400}",
        ["field 'solver.approach_angle_deg'", "400.0", "[0, 180]"],
    ),
    (
        "polyline points in mm",
        "paths: [{name: p, kind: polyline, points_mm: [[1, 2, 3]]}]",
        ["field 'paths[0].points_mm'", "[[1.0, 2.0, 3.0]]", "two vertices"],
    ),
    ("unknown obstacle kind", "obstacles: [{name: s, kind: blob}]", ["field 'obstacles[0].kind'", "'blob'"]),
    (
        "collision points over the limit",
        f"collision: {{points_per_mm: 100000}}\nobstacles: [{SPHERE}]",
        ["field 'collision.points_per_mm'", "limit of 100,000"],
    ),
]


def _one_error_line(capsys) -> str:
    out = capsys.readouterr()
    text = out.out + out.err
    assert "Traceback" not in text
    errors = [line for line in text.splitlines() if line.startswith("hyperik: error:")]
    assert len(errors) == 1, text
    return errors[0]


@pytest.mark.parametrize("text,expected", [c[1:] for c in SCENARIO_CASES], ids=[c[0] for c in SCENARIO_CASES])
def test_bad_scenario_is_one_line_and_exit_2(tmp_path, capsys, text, expected):
    """A bad scenario file makes `hyperik run` exit 2 with one error line naming the file, the field and the value."""
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(text if isinstance(text, bytes) else text.encode())
    assert main(["run", str(bad), "--out", str(tmp_path / "out"), "--no-html"]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"hyperik: error: {bad}: ")
    for part in expected:
        assert part in line, line


# (id, arguments, substrings of the one error line); {tmp} is a fresh folder.
CLI_CASES = [
    ("no command", [], ["COMMAND"]),
    ("unknown option", ["ik", "--frobnicate"], ["unrecognized arguments: --frobnicate"]),
    ("negative seed", ["ik", "--target-mm", "1", "2", "3", "--seed", "-1"], ["argument --seed", "-1", ">= 0"]),
    ("seed not a number", ["ik", "--target-mm", "1", "2", "3", "--seed", "x"], ["argument --seed", "'x'"]),
    ("zero starts", ["ik", "--target-mm", "1", "2", "3", "--starts", "0"], ["argument --starts", "0"]),
    ("negative starts", ["ik", "--target-mm", "1", "2", "3", "--starts", "-1"], ["argument --starts", "-1"]),
    ("huge target", ["ik", "--target-mm", "1e308", "0", "0"], ["argument --target-mm", "1e+308"]),
    ("nan target", ["ik", "--target-mm", "nan", "0", "0"], ["argument --target-mm", "nan"]),
    ("no target", ["ik"], ["--target-mm", "is required"]),
    ("unknown solver", ["ik", "--target-mm", "1", "2", "3", "--solver", "gauss"], ["argument --solver", "'gauss'"]),
    ("zero time budget", ["ik", "--target-mm", "1", "2", "3", "--time-budget-s", "0"], ["argument --time-budget-s"]),
    ("bench with no targets", ["bench", "ik", "--targets", "0"], ["argument --targets", "0"]),
    ("bench with no seeds", ["bench", "clutter", "--seeds", "0"], ["argument --seeds", "0"]),
    ("urdf with 10,000 modules", ["urdf", "--modules", "10000", "--out", "-"], ["argument --modules", "10000", "100"]),
    ("urdf with zero modules", ["urdf", "--modules", "0", "--out", "-"], ["argument --modules", "0"]),
    ("urdf with zero length", ["urdf", "--link-length-mm", "0", "--out", "-"], ["argument --link-length-mm", "0"]),
    ("urdf into a file", ["urdf", "--out", "{tmp}/afile"], ["argument --out", "afile", "existing file"]),
    ("urdf into /proc", ["urdf", "--out", "/proc/x"], ["argument --out", "'/proc/x'", "cannot be created"]),
    ("run into a file", ["run", "{tmp}/good.yaml", "--out", "{tmp}/afile"], ["argument --out", "existing file"]),
    ("run into /proc", ["run", "{tmp}/good.yaml", "--out", "/proc/x"], ["argument --out", "'/proc/x'"]),
    ("missing scenario", ["run", "{tmp}/nope.yaml", "--out", "{tmp}/out"], ["nope.yaml: does not exist"]),
    ("scenario is a folder", ["run", "{tmp}", "--out", "{tmp}/out"], ["is a folder"]),
]


@pytest.mark.parametrize("args,expected", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_bad_argument_is_one_line_and_exit_2(tmp_path, capsys, args, expected):
    """A bad command-line argument exits 2 with one error line naming the argument and the value."""
    (tmp_path / "afile").write_text("in the way\n")
    (tmp_path / "good.yaml").write_text("targets_mm: [[18, 18, 20]]\n")
    assert main([a.replace("{tmp}", str(tmp_path)) for a in args]) == 2
    line = _one_error_line(capsys)
    for part in expected:
        assert part in line, line


def test_bad_file_among_good_ones_is_reported_and_the_others_run(tmp_path, capsys):
    """`hyperik run a.yaml bad.yaml c.yaml` solves a and c, prints one line for bad.yaml and exits 2."""
    for name in ("a", "c"):
        (tmp_path / f"{name}.yaml").write_text("targets_mm: [[18, 18, 20]]\nsolver: {history: false}\n")
    (tmp_path / "bad.yaml").write_text("arm: {modules: 10000}\n")
    args = [str(tmp_path / f) for f in ("a.yaml", "bad.yaml", "c.yaml")]
    assert main(["run", *args, "--out", str(tmp_path / "out"), "--no-html"]) == 2
    line = _one_error_line(capsys)
    assert "bad.yaml: field 'arm.modules': 10000" in line
    for name in ("a", "c"):
        assert (tmp_path / "out" / name / "results.json").exists()
    assert not (tmp_path / "out" / "bad").exists()


def test_every_bad_file_between_two_good_ones_is_one_line(tmp_path, capsys):
    """`hyperik run a.yaml <every bad case> c.yaml` prints one line per bad file, in order, still solves a and c, exits 2."""
    good = "targets_mm: [[18, 18, 20]]\nsolver: {history: false}\n"
    files = [tmp_path / "a.yaml"]
    files[0].write_text(good)
    for k, (_, text, _) in enumerate(SCENARIO_CASES):
        files.append(tmp_path / f"bad{k:02d}.yaml")
        files[-1].write_bytes(text if isinstance(text, bytes) else text.encode())
    files.append(tmp_path / "c.yaml")
    files[-1].write_text(good)
    assert main(["run", *map(str, files), "--out", str(tmp_path / "out"), "--no-html"]) == 2
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    errors = [line for line in out.err.splitlines() if line.startswith("hyperik: error:")]
    assert [line.split(": ")[2] for line in errors] == [str(f) for f in files[1:-1]]
    for k, (_, _, expected) in enumerate(SCENARIO_CASES):
        assert all(part in errors[k] for part in expected), errors[k]
    for name in ("a", "c"):
        assert json.loads((tmp_path / "out" / name / "results.json").read_text())["targets"][0]["success"]


def test_readme_scenario_example_loads():
    """The scenario example of the README loads as written (YAML 1.2 floats: 1e-6 is a number)."""
    sc = load_scenario_text(
        "description: What this shows.\n"
        "arm: {modules: 4, link_lengths_mm: [20], link_radius_mm: 2}   # one length = all links\n"
        "targets_mm: [[18, 18, 20], [38, 35, 25]]\n"
        "solver: {name: snopt, solve_type: first, time_budget_s: 2, tolerance_mm: 1e-6}\n"
        "multistart: {kind: multistart, starts: 10, local_solver: nelder-mead, starts_sweep: [10, 20, 30, 40]}\n"
        "seed: 0\n",
        file="README.md",
    )
    assert sc.solver.tolerance_mm == 1e-6 and sc.arm_spec().num_positions == 9


@pytest.mark.parametrize(
    "text,old,new",
    [
        ("obstacles: [{name: s, type: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]", "obstacles[0].type", "kind"),
        ("paths: [{name: l, type: line, points_mm: [[18, 18, 20], [20, 18, 20]]}]", "paths[0].type", "kind"),
        ("collision: {penalty: 100}", "collision.penalty", "box_penalty"),
        (f"paths: [{{name: l, {LINE}, penalty: false}}]", "paths[0].penalty", "penalty_method"),
        ("solver: {method: snopt}", "solver.method", "name"),
    ],
)
def test_deprecated_keys_load_with_a_future_warning(text, old, new):
    """An old key (`type:`, `penalty:`, `solver.method`) still loads, with a FutureWarning naming the old and the new key."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_scenario_text(text, file="old.yaml")
    messages = [str(w.message) for w in caught if issubclass(w.category, FutureWarning)]
    assert any(old in m and new in m for m in messages), messages


# Model files for `hyperik ik --model`: a two-link arm whose joint j1 moves link l1.
INERTIA = '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>'


def _arm_urdf(origin='xyz="0 0 0.1"', axis="0 0 1", limit='lower="-1" upper="1"', extra=""):
    return (
        '<?xml version="1.0"?>\n<robot name="arm">\n'
        f'<link name="base">{INERTIA}</link>\n<link name="l1">{INERTIA}</link>\n'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        f'<origin {origin}/><axis xyz="{axis}"/><limit {limit}/></joint>\n{extra}</robot>\n'
    )


# (id, file name, contents, extra arguments, substrings of the one error line after the file)
MODEL_CASES = [
    ("binary file", "arm.urdf", bytes(range(256)) * 8, [], ["is not a text file"]),
    ("empty file", "arm.urdf", b"", [], ["is empty"]),
    ("not XML", "arm.urdf", b"name: arm\nlinks: []\n", [], ["is not XML"]),
    ("no links", "arm.urdf", b'<?xml version="1.0"?><robot name="arm"/>', [], ["has no <link> element"]),
    (
        "xacro file",
        "arm.urdf.xacro",
        b'<robot name="arm"/>',
        [],
        ["is a xacro file", "xacro arm.urdf.xacro > arm.urdf"],
    ),
    (
        "xacro macros in a urdf",
        "arm.urdf",
        _arm_urdf(origin='xyz="0 0 ${l}"').replace(
            'name="arm"', 'name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro"'
        ),
        [],
        ["xacro macros", "run xacro first"],
    ),
    (
        "nan in origin xyz",
        "arm.urdf",
        _arm_urdf(origin='xyz="0 nan 0.1"'),
        [],
        ["field 'joint 'j1' <origin> xyz'", "'0 nan 0.1'", "3 finite numbers"],
    ),
    (
        "inf in origin rpy",
        "arm.urdf",
        _arm_urdf(origin='xyz="0 0 0.1" rpy="0 inf 0"'),
        [],
        ["field 'joint 'j1' <origin> rpy'", "'0 inf 0'"],
    ),
    ("nan in axis", "arm.urdf", _arm_urdf(axis="nan 0 1"), [], ["field 'joint 'j1' <axis> xyz'", "'nan 0 1'"]),
    (
        "lower above upper",
        "arm.urdf",
        _arm_urdf(limit='lower="1" upper="-1"'),
        [],
        ["field 'joint 'j1' <limit>'", "'lower=1 upper=-1'", "lower limit above"],
    ),
    (
        "base frame is the tip",
        "arm.urdf",
        _arm_urdf(),
        ["--base-frame", "l1"],
        ["field 'base_frame'", "the chain from 'l1' to 'l1' has no movable joints"],
    ),
]


@pytest.mark.parametrize("name,data,extra,expected", [c[1:] for c in MODEL_CASES], ids=[c[0] for c in MODEL_CASES])
def test_bad_model_file_is_one_line_and_exit_2(tmp_path, capsys, name, data, extra, expected):
    """A bad `--model` file exits 2 with one stderr line naming the file and the element, no traceback."""
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    code = main(["ik", "--model", str(path), "--tip-frame", "l1", "--target-mm", "0", "0", "100", *extra])
    out = capsys.readouterr()
    assert code == 2 and out.out == ""
    assert out.err.count("\n") == 1, out.err
    line = _one_error_line_of(out)
    assert line.startswith(f"hyperik: error: {path}: "), line
    for part in expected:
        assert part in line, line


def _one_error_line_of(out) -> str:
    text = out.out + out.err
    assert "Traceback" not in text
    (line,) = [line for line in text.splitlines() if line.startswith("hyperik: error:")]
    return line


def test_lower_above_upper_exits_2_from_the_installed_command(tmp_path):
    """The real `hyperik` process exits 2 with one line where Drake's assertion ended it with 1."""
    import subprocess
    import sys

    path = tmp_path / "arm.urdf"
    path.write_text(_arm_urdf(limit='lower="1" upper="-1"'))
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "drake_hyperik.app._cli",
            "ik",
            "--model",
            str(path),
            "--tip-frame",
            "l1",
            "--target-mm",
            "0",
            "0",
            "100",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [
        f"hyperik: error: {path}: field 'joint 'j1' <limit>': "
        "'lower=1 upper=-1' has its lower limit above its upper one"
    ]


def test_model_file_warnings_are_one_line_each(tmp_path, capsys):
    """Drake's parser warnings and a capsule fallback are each one `hyperik: warning:` line naming the file."""
    (tmp_path / "broken.stl").write_text("not an STL file")
    mesh = '<collision><geometry><mesh filename="broken.stl"/></geometry></collision>'
    text = _arm_urdf(extra='<transmission name="t1"><type>x</type></transmission>\n' * 12)
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(f'<link name="l1">{INERTIA}', f'<link name="l1">{INERTIA}{mesh}'))
    code = main(["ik", "--model", str(path), "--tip-frame", "l1", "--target-mm", "0", "0", "100"])
    err = capsys.readouterr().err
    assert code == 0 and "Traceback" not in err and "literal-string" not in err
    assert err.splitlines() == [
        f"hyperik: warning: {path}: 12 Drake parser warnings of this kind: A <transmission> has a "
        "type that isn't 'SimpleTransmission'. Drake only supports 'SimpleTransmission'; all other "
        "transmission types will be ignored.",
        f"hyperik: warning: {path}: link 'l1': collision mesh broken.stl: trimesh finds no "
        "triangles in it; capsules of radius 2 mm stand in for it",
    ], err


def test_what_a_method_cannot_do_is_a_separate_not_supported_error(tmp_path):
    """A combination no method can honour raises Unsupported (an InputError, exit 2) whose line says "not supported"."""
    from drake_hyperik.app._cli import main
    from drake_hyperik.errors import Unsupported
    from drake_hyperik.scenario._load import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(
        "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]\n"
        "targets_mm: [[18, 18, 20]]\nsolver: {name: lm}\n"
    )
    with pytest.raises(Unsupported, match="not supported: "):
        load_scenario(path)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-html"]) == 2
