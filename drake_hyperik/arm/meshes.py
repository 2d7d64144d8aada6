"""Mesh URIs of a URDF/SDF model: resolve them, convert STL/DAE to OBJ.

Drake's collision pipeline refuses STL and DAE meshes, and Meshcat wants OBJ
or glTF.  Before Drake parses a model, :func:`rewrite_model` reads its XML,
resolves every ``<mesh>`` of a ``<collision>`` or ``<visual>`` (``package://``
through the given package folders, ``file://`` and relative paths against the
model file's folder), converts STL/DAE files to OBJ in a cache folder keyed by
a hash of the file, and writes absolute ``file://`` URIs back.  When a mesh
cannot be converted (``trimesh`` is missing or fails) the element is dropped;
a link left with no collision geometry then gets capsules (see
``model_file``).

``trimesh`` is an optional dependency, imported only when a mesh needs it.
"""

from __future__ import annotations

import hashlib
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlparse

from drake_hyperik.errors import InputError

__all__ = ["RewrittenModel", "default_cache_dir", "resolve_uri", "convert_mesh", "rewrite_model"]

CONVERTIBLE = (".stl", ".dae")
MODEL = "model"
CONVERTED = "converted meshes"
DROPPED = "dropped"


@dataclass
class RewrittenModel:
    """A model's XML with every mesh URI absolute and drake-loadable.

    Attributes:
        text: The rewritten XML.
        extension: ``"urdf"`` or ``"sdf"``, for ``Parser.AddModelsFromString``.
        link_collision: Per link with ``<collision>`` elements in the file:
            ``"model"`` (kept as written), ``"converted meshes"`` (some mesh
            converted to OBJ) or ``"dropped"`` (no usable element left).
        notes: One line per dropped element, saying why.
    """

    text: str
    extension: str
    link_collision: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/drake_hyperik/meshes`` (``~/.cache/...`` by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "drake_hyperik" / "meshes"


def resolve_uri(uri: str, model_dir: Path, package_paths, *, file: str, field: str) -> Path:
    """The file a mesh URI names.

    Args:
        uri: ``package://name/rel``, ``file:///abs``, an absolute or a
            relative path (relative to ``model_dir``).
        model_dir: Folder of the model file.
        package_paths: Package name -> folder.
        file: The model file, for errors.
        field: The element, for errors.

    Raises:
        InputError: An unknown package or URI scheme.
    """
    parsed = urlparse(uri)
    if parsed.scheme == "package":
        if parsed.netloc not in package_paths:
            known = ", ".join(sorted(package_paths)) or "none"
            raise InputError(field, uri, f"names package '{parsed.netloc}', which is not in "
                             f"package_paths (given: {known})", file=file)
        return Path(package_paths[parsed.netloc]) / unquote(parsed.path).lstrip("/")
    if parsed.scheme == "file":
        path = Path(unquote(parsed.netloc + parsed.path))
    elif parsed.scheme in ("", ) or re.fullmatch(r"[A-Za-z]", parsed.scheme):
        path = Path(uri)
    else:
        raise InputError(field, uri, f"has URI scheme '{parsed.scheme}'; supported: package://, "
                         "file:// and plain paths", file=file)
    return path if path.is_absolute() else (model_dir / path)


def convert_mesh(path: Path, cache_dir: Path) -> Path | None:
    """An OBJ copy of an STL/DAE mesh, or None when it cannot be converted.

    The copy is ``cache_dir/<stem>-<sha256 of the file, 16 hex>.obj`` and is
    reused when present.  Needs the optional ``trimesh`` package.
    """
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    out = Path(cache_dir) / f"{path.stem}-{digest}.obj"
    if out.is_file():
        return out
    try:
        import trimesh  # optional dependency

        mesh = trimesh.load(str(path), force="mesh")
        if len(getattr(mesh, "faces", ())) == 0:
            return None
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".{os.getpid()}.tmp.obj")
        mesh.export(str(tmp), file_type="obj")
        tmp.replace(out)
        return out
    except Exception:  # noqa: BLE001 - any failure means "fall back to capsules"
        return None


def _parse_xml(path: Path) -> tuple[ET.Element, dict[str, str]]:
    """The root element and the namespace prefixes declared in the file."""
    text = path.read_text()
    try:
        namespaces = {p: u for _, (p, u) in ET.iterparse(path, events=("start-ns",))}
        return ET.fromstring(text), namespaces
    except ET.ParseError as error:
        if "unbound prefix" not in str(error):
            raise InputError("path", str(path), f"is not well-formed XML: {error}",
                             file=str(path)) from None
    # Drake accepts an undeclared drake: prefix; ElementTree does not.
    text = re.sub(r"<(robot|sdf)\b", r'<\1 xmlns:drake="http://drake.mit.edu"', text, count=1)
    return ET.fromstring(text), {"drake": "http://drake.mit.edu"}


def _mesh_uri_nodes(geometry_owner: ET.Element, is_sdf: bool):
    """(element holding the URI, attribute or None for text) of each mesh."""
    if is_sdf:
        return [(uri, None) for uri in geometry_owner.findall("geometry/mesh/uri")]
    return [(mesh, "filename") for mesh in geometry_owner.findall("geometry/mesh")]


def _rewrite_element(elem, is_sdf, ctx) -> str:
    """Rewrite the meshes of one <collision>/<visual>; MODEL, CONVERTED or DROPPED."""
    state = MODEL
    for node, attr in _mesh_uri_nodes(elem, is_sdf):
        uri = (node.get(attr) if attr else node.text or "").strip()
        field_name = f"link '{ctx['link']}' <{elem.tag}> mesh"
        path = resolve_uri(uri, ctx["dir"], ctx["packages"], file=ctx["file"], field=field_name)
        if not path.is_file():
            raise InputError(field_name, uri, f"refers to a missing file {path}", file=ctx["file"])
        if path.suffix.lower() in CONVERTIBLE:
            converted = convert_mesh(path, ctx["cache"])
            if converted is None:
                ctx["notes"].append(f"{field_name} {uri}: could not convert to OBJ; dropped")
                return DROPPED
            path, state = converted, CONVERTED
        new_uri = path.resolve().as_uri()
        if attr:
            node.set(attr, new_uri)
        else:
            node.text = new_uri
    return state


def rewrite_model(path: Path, package_paths, cache_dir: Path | None = None) -> RewrittenModel:
    """The model's XML with meshes resolved, converted or dropped.

    Args:
        path: A ``.urdf`` or ``.sdf`` file.
        package_paths: Package name -> folder, for ``package://`` URIs.
        cache_dir: Folder of converted meshes; :func:`default_cache_dir` if None.

    Raises:
        InputError: Malformed XML, an unknown package or a missing mesh file.
    """
    path = Path(path)
    root, namespaces = _parse_xml(path)
    is_sdf = root.tag == "sdf"
    ctx = {"dir": path.parent.resolve(), "packages": dict(package_paths), "file": str(path),
           "cache": Path(cache_dir) if cache_dir else default_cache_dir(), "notes": []}
    link_collision: dict[str, str] = {}
    for link in root.iter("link"):
        ctx["link"] = link.get("name", "?")
        states = []
        for tag in ("collision", "visual"):
            for elem in list(link.findall(tag)):
                state = _rewrite_element(elem, is_sdf, ctx)
                if state == DROPPED:
                    link.remove(elem)
                if tag == "collision":
                    states.append(state)
        if states:
            usable = [s for s in states if s != DROPPED]
            link_collision[ctx["link"]] = (DROPPED if not usable else
                                           CONVERTED if CONVERTED in usable else MODEL)
    for prefix, uri in namespaces.items():
        if prefix:
            ET.register_namespace(prefix, uri)
    text = ET.tostring(root, encoding="unicode")
    return RewrittenModel(text, "sdf" if is_sdf else "urdf", link_collision, ctx["notes"])
