"""A user's model file read as XML and checked before Drake parses it.

:func:`read_model_xml` refuses, as an :class:`~drake_hyperik.errors.InputError`
naming the file, what is not the XML text of a URDF or SDF model: a missing
file, another suffix, a xacro file (or a URDF still holding xacro macros), a
binary, empty or non-XML file, a model without links.
:func:`check_model_xml` refuses, naming the element, what Drake would answer
with a bare ``ValueError`` or a failed assertion that ends the process: a
number that is not finite (or a vector of the wrong length) in origins, axes,
inertias, limits and geometry, a joint whose lower limit exceeds its upper
one, a negative velocity or acceleration limit.
"""

from __future__ import annotations

import io
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from drake_hyperik.errors import InputError

__all__ = ["read_model_xml", "check_model_xml", "DRAKE_NS"]

DRAKE_NS = "http://drake.mit.edu"


def read_model_xml(path: Path) -> tuple[ET.Element, dict[str, str]]:
    """The model's root element and the namespace prefixes it declares.

    Raises:
        InputError: On field ``path``: the file is missing, not a ``.urdf`` or
            ``.sdf``, a xacro file, or not the XML text of a model with links.
    """
    path = Path(path)
    file = str(path)
    _check_path(path, file)
    return _read_xml(path, file)


def check_model_xml(root: ET.Element, file: str):
    """Every number Drake reads is finite and every joint's limits are ordered.

    Raises:
        InputError: Naming the element, e.g. ``joint 'j1' <origin> xyz``.
    """
    _check_numbers(root, file)
    _check_limits(root, file)


def _check_path(path: Path, file: str):
    """The file exists and is a URDF or SDF (a xacro file is named as one)."""
    if not path.is_file():
        raise InputError("path", file, "does not exist or is not a file", file=file)
    if path.suffix.lower() == ".xacro":
        out = path.name.removesuffix(path.suffix)
        out = out if out.lower().endswith((".urdf", ".sdf")) else f"{out}.urdf"
        raise _xacro_error(path, file, "is a xacro file", out)
    if path.suffix.lower() not in (".urdf", ".sdf"):
        raise InputError("path", file, "is neither a .urdf nor an .sdf file", file=file)


def _xacro_error(path: Path, file: str, what: str, out: str) -> InputError:
    return InputError("path", file, f"{what}: run xacro first (xacro {path.name} > {out}) and "
                      "load its output", file=file)


# Reading the XML ---------------------------------------------------------------------------

def _read_xml(path: Path, file: str) -> tuple[ET.Element, dict[str, str]]:
    """The root element and the namespace prefixes declared; InputError if the
    file is not the XML text of a URDF or SDF model."""
    try:
        data = path.read_bytes()
    except OSError as error:
        raise InputError("path", file, f"cannot be read ({error.strerror or error})",
                         file=file) from None
    text = _decode(data, file)
    if not text.strip():
        raise InputError("path", file, "is empty; a URDF or SDF model is XML text", file=file)
    if not text.lstrip().startswith("<"):
        start = " ".join(text.split())[:30]
        raise InputError("path", file, f"is not XML: it starts with {start!r}, and a URDF or SDF "
                         "file starts with '<'", file=file)
    if re.search(r"<xacro:|xmlns:xacro\s*=|\$\{|\$\(find ", text):
        raise _xacro_error(path, file, "holds xacro macros (xacro: elements or ${...})",
                           f"{path.stem}.expanded{path.suffix}")
    root, namespaces = _parse_xml_text(text, file)
    if root.tag not in ("robot", "sdf"):
        raise InputError("path", file, f"is XML whose root element is <{root.tag}>, not <robot> "
                         "(URDF) or <sdf>", file=file)
    if next(root.iter("link"), None) is None and next(root.iter("include"), None) is None:
        kind = "SDF" if root.tag == "sdf" else "URDF"
        raise InputError("path", file, f"has no <link> element; a {kind} model needs at least "
                         "one link", file=file)
    return root, namespaces


def _decode(data: bytes, file: str) -> str:
    """The file's text, in the encoding its XML declaration names (UTF-8 by default)."""
    declared = re.match(rb"\s*<\?xml[^>]*encoding=[\"']([A-Za-z0-9._-]+)", data)
    encoding = declared.group(1).decode() if declared else "utf-8-sig"  # -sig: skip a BOM
    try:
        text = data.decode(encoding)
    except (UnicodeDecodeError, LookupError) as error:
        name = "UTF-8" if encoding == "utf-8-sig" else encoding
        where = (f"byte 0x{data[error.start]:02x} at offset {error.start} is not {name}"
                 if isinstance(error, UnicodeDecodeError) else f"unknown encoding {encoding!r}")
        raise InputError("path", file, f"is not a text file ({where}); a URDF or SDF model is "
                         "XML text", file=file) from None
    if "\x00" in text:
        raise InputError("path", file, "is not a text file (it holds NUL bytes); a URDF or SDF "
                         "model is XML text", file=file)
    return text


def _parse_xml_text(text: str, file: str) -> tuple[ET.Element, dict[str, str]]:
    try:
        namespaces = {p: u for _, (p, u) in ET.iterparse(io.StringIO(text), events=("start-ns",))}
        return ET.fromstring(text), namespaces
    except ET.ParseError as error:
        if "unbound prefix" not in str(error):
            raise InputError("path", file, f"is not well-formed XML: {error}",
                             file=file) from None
    # Drake accepts an undeclared drake: prefix; ElementTree does not.
    text = re.sub(r"<(robot|sdf)\b", rf'<\1 xmlns:drake="{DRAKE_NS}"', text, count=1)
    try:
        return ET.fromstring(text), {"drake": DRAKE_NS}
    except ET.ParseError as error:
        raise InputError("path", file, f"is not well-formed XML: {error}", file=file) from None


# Checking the numbers ----------------------------------------------------------------------

# URDF attributes that are vectors (allowed lengths), and the elements whose attributes are
# numbers; Drake throws a bare ValueError on a vector that is not finite or of the wrong length.
_URDF_VECTORS = {"xyz": (3,), "rpy": (3,), "size": (3,), "scale": (1, 3)}
_URDF_SCALARS = {"mass": ("value",), "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                 "limit": ("lower", "upper", "effort", "velocity", "acceleration"),
                 "sphere": ("radius",), "cylinder": ("radius", "length"),
                 "capsule": ("radius", "length"), "dynamics": ("damping", "friction"),
                 "mimic": ("multiplier", "offset")}
# URDF elements Drake ignores, whose contents are anyone's (Gazebo, ros2_control).
_URDF_IGNORED = ("gazebo", "ros2_control")
# SDF elements whose text is numbers; lower and upper limits may be +-inf (no limit).
_SDF_NUMBERS = ("pose", "xyz", "lower", "upper", "effort", "velocity", "mass", "ixx", "ixy",
                "ixz", "iyy", "iyz", "izz", "radius", "length", "size", "scale", "damping",
                "friction", "spring_reference", "spring_stiffness")
_SDF_IGNORED = ("plugin",)


def _local(tag: str) -> str:
    return tag.rpartition("}")[2]


def _elements(root: ET.Element, ignored):
    """(element, its local tag, its label: ``joint 'j1' <origin>``) of every element."""
    def walk(elem, owner, path):
        tag = _local(elem.tag)
        if tag in ignored:
            return
        if tag in ("link", "joint", "frame", "model") and elem.get("name") is not None:
            owner, path = f"{tag} '{elem.get('name')}'", ""
        else:
            path = f"{path}<{tag}>"
        yield elem, tag, " ".join(x for x in (owner, path) if x)
        for child in elem:
            yield from walk(child, owner, path)
    yield from walk(root, "", "")


def _floats(text: str) -> list[float] | None:
    try:
        return [float(x) for x in text.split()]
    except ValueError:
        return None


def _check_numbers(root: ET.Element, file: str):
    """Every number Drake reads is a finite number (vectors of the right length)."""
    if root.tag == "sdf":
        for elem, tag, label in _elements(root, _SDF_IGNORED):
            if tag not in _SDF_NUMBERS or len(elem):
                continue
            values = _floats(elem.text or "")
            ok_inf = tag in ("lower", "upper")
            if values is None or not all(math.isfinite(v) or (ok_inf and math.isinf(v))
                                         for v in values):
                raise InputError(label, (elem.text or "").strip(), "must be finite numbers",
                                 file=file)
        return
    for elem, tag, label in _elements(root, _URDF_IGNORED):
        for key, text in elem.attrib.items():
            name = _local(key)
            lengths = _URDF_VECTORS.get(name)
            numeric = (lengths or name in _URDF_SCALARS.get(tag, ())
                       or (name == "value" and elem.tag.startswith(f"{{{DRAKE_NS}}}")))
            if not numeric:
                continue
            values = _floats(text)
            if values is None or len(values) not in (lengths or (1,)) \
                    or not all(map(math.isfinite, values)):
                wanted = (f"{' or '.join(map(str, lengths))} finite numbers" if lengths
                          else "a finite number")
                raise InputError(f"{label} {name}", text, f"must be {wanted}", file=file)


def _check_limits(root: ET.Element, file: str):
    """Each joint's lower limit <= upper limit, velocity and acceleration limits >= 0
    (Drake would stop the process with a failed assertion)."""
    is_sdf = root.tag == "sdf"
    for elem, tag, label in _elements(root, _SDF_IGNORED if is_sdf else _URDF_IGNORED):
        if tag != "joint" or elem.get("name") is None:
            continue
        if is_sdf:
            limits = [(f"{label} <{axis}><limit>", {c.tag: c.text for c in limit})
                      for axis in ("axis", "axis2") for limit in elem.findall(f"{axis}/limit")]
        else:
            limits = [(f"{label} <limit>", {_local(k): v for k, v in limit.attrib.items()})
                      for limit in elem.findall("limit")]
        for where, values in limits:
            values = {k: v.strip() for k, v in values.items() if v and v.strip()}
            lower, upper = values.get("lower"), values.get("upper")
            if lower is not None and upper is not None and float(lower) > float(upper):
                raise InputError(where, f"lower={lower} upper={upper}",
                                 "has its lower limit above its upper one", file=file)
            for name in () if is_sdf else ("velocity", "acceleration"):
                if name in values and float(values[name]) < 0:
                    raise InputError(f"{where} {name}", values[name], "must not be negative",
                                     file=file)
