"""The package's architecture: one-way imports, no private names across modules, bundled data."""

import ast
import importlib
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "drake_hyperik"


def _module(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path):
    """(imported module, names) of every drake_hyperik import in ``path``, lazy ones included."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("drake_hyperik"):
            yield node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("drake_hyperik"):
                    yield a.name, []


def _graph() -> dict[str, set[str]]:
    modules = {_module(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for mod, path in modules.items():
        deps = set()
        for target, names in _imports(path):
            for name in names or [None]:
                sub = f"{target}.{name}" if name else target
                deps.add(sub if sub in modules else target)
        graph[mod] = {d for d in deps if d in modules and d != mod}
    return graph


def test_no_import_cycles():
    """No chain of imports (lazy ones included) among the package's modules leads back to its start."""
    graph = _graph()
    state: dict[str, int] = {}

    def visit(node, stack):
        state[node] = 1
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                pytest.fail("import cycle: " + " -> ".join(stack[stack.index(dep) :] + [dep]))
            if dep not in state:
                visit(dep, stack + [dep])
        state[node] = 2

    for mod in sorted(graph):
        if mod not in state:
            visit(mod, [mod])


def test_no_private_names_imported_across_modules():
    """No module imports another module's ``_private`` name."""
    bad = [
        f"{_module(p)} imports {name} from {target}"
        for p in PKG.rglob("*.py")
        for target, names in _imports(p)
        for name in names
        if name.startswith("_") and not name.startswith("__")
    ]
    assert not bad, bad


def test_modules_are_small():
    """Every module is under about 400 lines, so one concept fits in one file."""
    big = {_module(p): n for p in PKG.rglob("*.py") if (n := len(p.read_text().splitlines())) > 450}
    assert not big, big


def test_no_matplotlib_backend_switch_at_import():
    """Importing any module leaves matplotlib's backend alone (no side effects at import)."""
    offenders = [_module(p) for p in PKG.rglob("*.py") if "matplotlib.use(" in p.read_text()]
    assert not offenders, offenders


def test_lower_stages_do_not_import_higher_ones():
    """Each stage imports only the stages below it: arm < scene < ik < paths < scenario < report < bench = reach < app."""
    order = {
        "units": 0,
        "errors": 0,
        "resources": 0,
        "arm": 1,
        "scene": 2,
        "ik": 3,
        "paths": 4,
        "scenario": 5,
        "report": 6,
        "bench": 7,
        "reach": 7,
        "app": 8,
    }
    bad = []
    for mod, deps in _graph().items():
        if mod == "drake_hyperik":  # the curated public API re-exports every stage
            continue
        stage = mod.split(".")[1] if "." in mod else "errors"
        for dep in deps:
            dep_stage = dep.split(".")[1] if "." in dep else "errors"
            if (
                stage in order
                and dep_stage in order
                and order[dep_stage] > order[stage]
                and not (stage == "report" and dep_stage == "scenario")
            ):
                bad.append(f"{mod} -> {dep}")
    assert not bad, bad


def test_wheel_carries_scenarios_and_urdfs(tmp_path):
    """A built wheel contains every bundled scenario and URDF file."""
    root = PKG.parent
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(root)], check=True
    )
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder, pattern in (("scenarios", "*.yaml"), ("urdf", "*.urdf")):
        for f in (root / folder).glob(pattern):
            assert f"drake_hyperik/data/{folder}/{f.name}" in names, f.name


FACADES = ("drake_hyperik", "drake_hyperik.reach", "drake_hyperik.report")


def test_only_the_facades_define_a_public_surface():
    """Every module under a stage folder is private by name (``_x.py``) and only the facades have an ``__all__``."""
    facades = {PKG / "__init__.py", PKG / "reach" / "__init__.py", PKG / "report" / "__init__.py"}
    public = [
        str(p.relative_to(PKG)) for p in PKG.glob("*/*.py") if p.name != "__init__.py" and not p.name.startswith("_")
    ]
    assert not public, public
    with_all = [
        str(p.relative_to(PKG))
        for p in PKG.glob("*/*.py")
        if p not in facades and re.search(r"^__all__", p.read_text(), re.M)
    ]
    assert not with_all, with_all


def test_facades_export_what_they_name_and_the_api_page_lists_it():
    """Every name in a facade's ``__all__`` resolves, and docs/api.md names each of them."""
    api = (PKG.parent / "docs" / "api.md").read_text()
    for name in FACADES:
        module = importlib.import_module(name)
        assert not [n for n in module.__all__ if not hasattr(module, n)], name
        unlisted = [n for n in module.__all__ if n != "__version__" and f"`{n}`" not in api]
        assert not unlisted, (name, unlisted)


def test_tutorials_import_the_facades_only():
    """The tutorials, the user's first code, import only public names (no ``_private`` module)."""
    bad = [
        f"{nb.name}: {line.strip()}"
        for nb in (PKG.parent / "tutorials").glob("*.ipynb")
        for line in nb.read_text().splitlines()
        if re.search(r"drake_hyperik[.\w]*\._", line)
    ]
    assert not bad, bad
