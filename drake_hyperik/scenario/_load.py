"""Loading scenario files: YAML -> checked ``Scenario``, every mistake one clear error.

The file is read as UTF-8 and parsed once with PyYAML (libyaml's parser when
installed) under YAML 1.2 core-schema scalars (``1e-6`` is a number, as a user
means it, where YAML 1.1 reads a string; ``on`` is a string, not true).
Before anything is constructed the document is bounded: at most
``MAX_FILE_BYTES`` bytes, ``MAX_DEPTH`` levels of nesting, ``MAX_NODES``
values after alias expansion (a 700-byte alias bomb is refused, not
expanded) and no key given twice.  Then the raw document is walked against the schema so that a
mistake is reported as one error naming the file, the field path as the user
wrote it and the bad value (``x.yaml: field 'arm.link_lengths_mm[2]': -3.0
must be > 0``), and loaded with ``pydrake.common.yaml.yaml_load_typed``
(unknown keys are errors).  Semantic checks, in the user's units, are
``scenario._validate.validate``.
"""

import dataclasses
import math
import re
import types
import typing
import warnings
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_hyperik.errors import InputError
from drake_hyperik.scenario._schema import Scenario

MAX_FILE_BYTES = 10_000_000
MAX_DEPTH = 32
MAX_NODES = 2_000_000
# Every number in a scenario is a length (mm), an angle (deg), a time (s), a
# count or a tolerance: none is meaningful beyond this magnitude, and refusing
# it up front keeps overflow out of every solver and plot.
MAX_ABS_NUMBER = 1e6


class _Yaml12Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]  # a base chosen at run time
    """SafeLoader (libyaml's parser when there is one) with YAML 1.2 core-schema scalars.

    PyYAML follows YAML 1.1, where ``1e-6`` is a string, ``on``/``no`` are
    booleans, ``010`` is octal 8, ``1:20`` is 80 and ``2001-12-14`` is a date.
    Here, as in YAML 1.2: ``1e-6``, ``.5`` and ``1E3`` are numbers; only
    ``true``/``false`` are booleans; ``010`` is ten (``0o10`` octal, ``0x10``
    hex); everything else is a string.
    """


_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Yaml12Loader.yaml_implicit_resolvers = {}
for _tag, _regexp, _first in [  # int before float: "4" is an integer
    ("null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""]),
    ("bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")),
    ("int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")),
    ("float", _FLOAT_12, list("-+0123456789.")),
    ("merge", re.compile(r"^(?:<<)$"), ["<"]),
]:
    _Yaml12Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", _regexp, _first)


def _construct_int(loader, node) -> int:
    text = loader.construct_scalar(node)
    if text.startswith(("0x", "0o")):
        return int(text[2:], 16 if text[1] == "x" else 8)
    return int(text, 10)


_Yaml12Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _yaml_error(e: Exception, file: str, text: str | None = None) -> InputError:
    """One line for a PyYAML error: where (line, column) and what."""
    if isinstance(e, yaml.MarkedYAMLError):
        mark = e.problem_mark or e.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = " ".join(str(e.problem or e.context or "").split())
        if e.problem and e.context:
            what += f" ({' '.join(str(e.context).split())})"
        if mark and text is not None:
            lines = text.splitlines()
            if mark.line < len(lines) and lines[mark.line][mark.column : mark.column + 1] == "\t":
                what += ": a tab; YAML indents with spaces"
        if "nesting depth" in what:  # libyaml's own bound (1000 levels)
            return InputError(None, None, f"nests deeper than {MAX_DEPTH} levels", file=file)
        return InputError(None, None, f"is not valid YAML{where}: {what}", file=file)
    first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    return InputError(None, None, f"is not valid YAML: {first}", file=file)


def _duplicate_key(n: "yaml.MappingNode", file: str) -> None:
    """Refuse a mapping that gives one key twice (YAML forbids it; PyYAML keeps the last)."""
    seen: dict[str, yaml.Mark] = {}
    for k, _ in n.value:
        if isinstance(k, yaml.ScalarNode) and k.value != "<<":
            if k.value in seen:
                first, mark = seen[k.value], k.start_mark
                raise InputError(
                    None,
                    None,
                    f"is not valid YAML at line {mark.line + 1}, column {mark.column + 1}: "
                    f"key {k.value!r} is given twice (first at line {first.line + 1})",
                    file=file,
                )
            seen[k.value] = k.start_mark


def _bounded_load(text: str, file: str):
    """The YAML document (None if empty), parsed once, refusing syntax errors, duplicate keys,
    deep nesting and alias bombs before anything is constructed."""
    loader = _Yaml12Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _bound(node, file)
        return loader.construct_document(node)
    except yaml.YAMLError as e:  # syntax, or an unknown tag such as !!python/object
        raise _yaml_error(e, file, text) from None
    except RecursionError:
        raise InputError(None, None, f"nests deeper than {MAX_DEPTH} levels", file=file) from None
    finally:
        loader.dispose()


def _bound(node, file: str) -> None:
    """Refuse duplicate keys, more than ``MAX_DEPTH`` levels and more than ``MAX_NODES`` values."""
    sizes: dict[int, int] = {}

    def size(n, depth: int) -> int:
        if depth > MAX_DEPTH:
            raise InputError(None, None, f"nests deeper than {MAX_DEPTH} levels", file=file)
        if id(n) in sizes:  # an alias: counted again at full size, computed once
            return sizes[id(n)]
        if isinstance(n, yaml.MappingNode):
            _duplicate_key(n, file)
            total = 1 + sum(size(k, depth + 1) + size(v, depth + 1) for k, v in n.value)
        elif isinstance(n, yaml.SequenceNode):
            total = 1 + sum(size(v, depth + 1) for v in n.value)
        else:
            total = 1
        if total > MAX_NODES:
            raise InputError(None, None, f"expands to more than {MAX_NODES:,} values (YAML aliases?)", file=file)
        sizes[id(n)] = total
        return total

    size(node, 0)


_KIND = {list: "list", str: "string", int: "number", float: "number", bool: "boolean"}


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _check(value, schema, path: str):
    """Raise InputError (no file yet) if ``value`` does not fit ``schema``."""
    origin = typing.get_origin(schema)
    if dataclasses.is_dataclass(schema):
        if not isinstance(value, dict):
            if not path:  # the document itself: a list or a scalar
                raise InputError(
                    None,
                    None,
                    f"holds a {_KIND.get(type(value), type(value).__name__)}, not a mapping of scenario fields "
                    f"({', '.join(typing.get_type_hints(schema))})",
                )
            raise InputError(path, value, f"must be a mapping of {_type_name(schema)} fields")
        hints = typing.get_type_hints(schema)
        for key, sub in value.items():
            if key not in hints:
                known = ", ".join(hints)
                raise InputError(f"{path}.{key}" if path else str(key), sub, f"is an unknown key (known: {known})")
            _check(sub, hints[key], f"{path}.{key}" if path else key)
        return
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(schema) if a is not type(None)]
        if value is None:
            return
        return _check(value, args[0], path)
    if origin is list:
        if not isinstance(value, list):
            raise InputError(path, value, "must be a list")
        (item,) = typing.get_args(schema)
        for i, v in enumerate(value):
            _check(v, item, f"{path}[{i}]")
        return
    if schema is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(path, value, "must be a number")
        if not math.isfinite(value):
            raise InputError(path, value, "must be finite")
        if abs(value) > MAX_ABS_NUMBER:
            raise InputError(path, value, f"is out of range (every number must be within +-{MAX_ABS_NUMBER:g})")
        return
    if schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(path, value, "must be an integer")
        if abs(value) > 2**62:
            raise InputError(path, value, "is out of range (must be within +-2**62)")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise InputError(path, value, "must be true or false")
        return
    if schema is str:
        if not isinstance(value, str):
            raise InputError(path, value, "must be a string")
        return


# Old key -> new key, per section (kept working, with a deprecation message).
_RENAMED = {
    "obstacles[]": {"type": "kind"},
    "paths[]": {"type": "kind", "penalty": "penalty_method"},
    "collision": {"penalty": "box_penalty"},
    "solver": {"method": "name"},
}


def _rename_deprecated(raw, file: str) -> None:
    """Rewrite old keys in place, warning once per key."""
    if not isinstance(raw, dict):
        return
    for section, renames in _RENAMED.items():
        name = section.rstrip("[]")
        value = raw.get(name)
        items = value if section.endswith("[]") and isinstance(value, list) else [value]
        for i, item in enumerate(items):
            if not isinstance(item, dict):
                continue
            for old, new in renames.items():
                if old in item and new not in item:
                    item[new] = item.pop(old)
                    where = f"{name}[{i}]" if section.endswith("[]") else name
                    warnings.warn(
                        f"{file}: field '{where}.{old}' is deprecated; call it '{new}'", FutureWarning, stacklevel=3
                    )


def load_scenario_text(text: str, *, file: str = "<text>", base_dir: str | Path | None = None) -> Scenario:
    """Parse and check scenario YAML ``text``; errors name ``file``.

    Args:
        text: The YAML document.
        file: The name errors give for it.
        base_dir: The folder relative paths inside the scenario resolve against.
    """
    from drake_hyperik.scenario._validate import validate

    if len(text) > MAX_FILE_BYTES:
        raise InputError(None, None, f"is larger than {MAX_FILE_BYTES:,} bytes", file=file)
    raw = _bounded_load(text, file)
    if raw is None:
        raise InputError(None, None, "is empty (a scenario needs at least targets_mm, paths or obstacles)", file=file)
    _rename_deprecated(raw, file)
    try:
        _check(raw, Scenario, "")
    except InputError as e:
        raise e.in_file(file) from None
    # Re-emitted canonically (numbers as YAML 1.1 floats, aliases expanded
    # within the bound checked above) for Drake's typed loader.
    canonical = yaml.dump(
        raw, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), default_flow_style=True, width=1 << 30
    )
    try:
        sc = yaml_load_typed(schema=Scenario, data=canonical)
    except (RuntimeError, ValueError) as e:  # should not happen after the walk
        raise InputError(None, None, f"could not be loaded ({e})", file=file) from None
    sc._file = file
    sc._base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    try:
        validate(sc)
    except InputError as e:
        raise e.in_file(file) from None
    return sc


def load_scenario(path: str | Path) -> Scenario:
    """Load and check the scenario file at ``path``."""
    path = Path(path)
    if not path.exists():
        raise InputError(None, None, "does not exist", file=str(path))
    if path.is_dir():
        raise InputError(None, None, "is a folder, not a scenario file", file=str(path))
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(None, None, f"is larger than {MAX_FILE_BYTES:,} bytes", file=str(path))
        data = path.read_bytes()
    except OSError as e:
        raise InputError(None, None, f"cannot be read ({e.strerror})", file=str(path)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(
            None, None, f"is not UTF-8 text (byte {e.start}: {data[e.start : e.start + 1]!r})", file=str(path)
        ) from None
    return load_scenario_text(text, file=str(path), base_dir=path.resolve().parent)
