"""Drake's parser for a model file: its warnings said once per kind naming the file, packages registered.

Drake logs parser warnings through spdlog; :func:`parse_model` keeps them,
collapses them to one ``warnings.warn`` line per kind naming the user's file,
and turns a parse error into an :class:`~drake_hyperik.errors.InputError`.
"""

from __future__ import annotations

import contextlib
import logging
import re
import warnings
from pathlib import Path

from drake_hyperik.errors import InputError

_DRAKE_PLACE = re.compile(
    r"(<literal-string>\.(urdf|sdf)|<data-string>)(:\d+)?:\s*"
    r"((error|warning):\s*)?"
)


@contextlib.contextmanager
def drake_log():
    """The records of the ``drake`` logger during the block, kept off the console."""
    records: list[logging.LogRecord] = []

    class Keep(logging.Handler):
        def emit(self, record):
            records.append(record)

    logger = logging.getLogger("drake")
    handlers, propagate = logger.handlers[:], logger.propagate
    logger.handlers, logger.propagate = [Keep()], False
    try:
        yield records
    finally:
        logger.handlers, logger.propagate = handlers, propagate


def drake_text(message: str) -> str:
    """A Drake message without its ``<literal-string>.urdf:1: warning:`` place."""
    return " ".join(_DRAKE_PLACE.sub("", message).split())


def parse_model(parser, model, file: str) -> tuple:
    """The model instances Drake adds; its warnings said once per kind, naming ``file``."""
    with drake_log() as records:
        try:
            instances = tuple(parser.AddModelsFromString(model.text, model.extension))
        except (RuntimeError, ValueError, SystemExit) as error:
            # SystemExit: a failed assertion inside Drake; the checks above should forestall it.
            said = [drake_text(r.getMessage()) for r in records if r.levelno >= logging.ERROR]
            message = "; ".join(dict.fromkeys(said + [drake_text(str(error))]))
            raise InputError("path", file, f"is not a model Drake can parse: {message}", file=file) from None
    kinds: dict[str, int] = {}
    for record in records:
        if record.levelno >= logging.WARNING:
            kind = drake_text(record.getMessage())
            kinds[kind] = kinds.get(kind, 0) + 1
        else:
            logging.getLogger("drake").handle(record)
    for kind, count in kinds.items():
        told = "a Drake parser warning" if count == 1 else f"{count} Drake parser warnings"
        warn_once(f"{file}: {told} of this kind: {kind}")
    return instances


_SAID: set[str] = set()


def warn_once(message: str) -> None:
    """Say ``message`` once per process (a scenario builds its arm's plant several times)."""
    if message not in _SAID:
        _SAID.add(message)
        warnings.warn(message, UserWarning, stacklevel=5)


def register_packages(parser, package_paths, file):
    package_map = parser.package_map()
    for name, folder in package_paths.items():
        if not Path(folder).is_dir():
            raise InputError("package_paths", name, f"points to {folder}, which is not a folder", file=file)
        folder = str(Path(folder).resolve())
        if package_map.Contains(name):
            if Path(package_map.GetPath(name)).resolve() != Path(folder):
                raise InputError(
                    "package_paths",
                    name,
                    f"is already registered with the parser at {package_map.GetPath(name)}",
                    file=file,
                )
            continue
        package_map.Add(name, folder)
