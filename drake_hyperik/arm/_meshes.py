"""Mesh URIs of a URDF/SDF model: resolve them, convert STL/DAE to OBJ.

Drake's collision pipeline refuses STL and DAE meshes, and Meshcat wants OBJ
or glTF.  Before Drake parses a model, :func:`rewrite_model` reads its XML,
resolves every ``<mesh>`` of a ``<collision>`` or ``<visual>`` (``package://``
through the given package folders, ``file://`` and relative paths against the
model file's folder), converts STL/DAE files to OBJ in a cache folder keyed by
a hash of the file, and writes absolute ``file://`` URIs back.  When a mesh
cannot be converted (``trimesh`` fails to read it) the element is dropped and
the reason kept; a link left with no collision geometry then gets capsules
(see ``model_file``, which says so on the console).

``trimesh`` (and ``pycollada`` for DAE) are regular dependencies, imported
only when a mesh needs them.
"""

from __future__ import annotations

import hashlib
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlparse

from drake_hyperik.errors import HyperIkError, InputError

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
        dropped_collision: Per link whose every ``<collision>`` was dropped:
            the first dropped mesh and why (``"meshes/a.dae: <reason>"``).
    """

    text: str
    extension: str
    link_collision: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    dropped_collision: dict[str, str] = field(default_factory=dict)


class MeshConversionError(HyperIkError):
    """A mesh that could not be converted to OBJ; the message says why."""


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
            raise InputError(
                field,
                uri,
                f"names package '{parsed.netloc}', which is not in package_paths (given: {known})",
                file=file,
            )
        return Path(package_paths[parsed.netloc]) / unquote(parsed.path).lstrip("/")
    if parsed.scheme == "file":
        path = Path(unquote(parsed.netloc + parsed.path))
    elif parsed.scheme in ("",) or re.fullmatch(r"[A-Za-z]", parsed.scheme):
        path = Path(uri)
    else:
        raise InputError(
            field, uri, f"has URI scheme '{parsed.scheme}'; supported: package://, file:// and plain paths", file=file
        )
    return path if path.is_absolute() else (model_dir / path)


def convert_mesh(path: Path, cache_dir: Path) -> Path:
    """An OBJ copy of an STL/DAE mesh.

    The copy is ``cache_dir/<stem>-<sha256 of the file, 16 hex>.obj`` and is
    reused when present.  Only vertices and faces are written (no normals,
    colours or textures: collision needs none, and computing normals is slow).

    Raises:
        MeshConversionError: ``trimesh`` (or ``pycollada`` for DAE) is missing,
            cannot read the file, or finds no triangles in it.
    """
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    out = Path(cache_dir) / f"{path.stem}-{digest}.obj"
    if out.is_file():
        return out
    try:
        import trimesh
        from trimesh.exchange.obj import export_obj
    except ImportError as error:  # a regular dependency, but an environment may lack it
        raise MeshConversionError(f"trimesh is not installed ({error})") from None
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as error:  # noqa: BLE001 - any reader failure is "cannot convert"
        detail = " ".join(f"{type(error).__name__}: {error}".split())[:200]
        raise MeshConversionError(f"trimesh cannot read it ({detail})") from None
    if len(getattr(mesh, "faces", ())) == 0:
        raise MeshConversionError("trimesh finds no triangles in it")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp.obj")
    tmp.write_text(export_obj(mesh, include_normals=False, include_color=False, include_texture=False))
    tmp.replace(out)
    return out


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
            try:
                path, state = convert_mesh(path, ctx["cache"]), CONVERTED
            except MeshConversionError as error:
                ctx["notes"].append(f"{field_name} {uri}: cannot be converted to OBJ: {error}; dropped")
                if elem.tag == "collision":
                    ctx["dropped"].setdefault(ctx["link"], f"{uri}: {error}")
                return DROPPED
        new_uri = path.resolve().as_uri()
        if attr:
            node.set(attr, new_uri)
        else:
            node.text = new_uri
    return state


def rewrite_model(
    root: ET.Element, namespaces: dict[str, str], *, path: Path, package_paths, cache_dir: Path | None = None
) -> RewrittenModel:
    """The model's XML with meshes resolved, converted or dropped.

    Args:
        root: The parsed ``<robot>`` or ``<sdf>`` element (changed in place).
        namespaces: Prefix -> URI of the namespaces the file declares, so
            the rewritten text keeps its prefixes (``drake:``).
        path: The ``.urdf`` or ``.sdf`` file, for relative URIs and errors.
        package_paths: Package name -> folder, for ``package://`` URIs.
        cache_dir: Folder of converted meshes; :func:`default_cache_dir` if None.

    Raises:
        InputError: An unknown package or a missing mesh file.
    """
    path = Path(path)
    is_sdf = root.tag == "sdf"
    ctx: dict[str, Any] = {
        "dir": path.parent.resolve(),
        "packages": dict(package_paths),
        "file": str(path),
        "cache": Path(cache_dir) if cache_dir else default_cache_dir(),
        "notes": [],
        "dropped": {},
    }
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
            link_collision[ctx["link"]] = DROPPED if not usable else CONVERTED if CONVERTED in usable else MODEL
    for prefix, uri in namespaces.items():
        if prefix:
            ET.register_namespace(prefix, uri)
    text = ET.tostring(root, encoding="unicode")
    dropped = {link: why for link, why in ctx["dropped"].items() if link_collision.get(link) == DROPPED}
    return RewrittenModel(text, "sdf" if is_sdf else "urdf", link_collision, ctx["notes"], dropped)
