"""What a Meshcat static HTML page draws, read back from its embedded commands (for the view tests).

``StaticHtml`` embeds every command as a base64 msgpack blob; ``read_scene``
replays them (objects, their material opacity, ``visible`` properties, the
camera) so a test can say, without a browser, what a viewer would show.
"""

from __future__ import annotations

import base64
import dataclasses
import re

import msgpack
import numpy as np


@dataclasses.dataclass
class DrawnScene:
    """The replayed scene: each object's opacity and position, hidden paths, the camera (world, z up)."""

    opacity: dict[str, float]
    position_m: dict[str, np.ndarray]
    hidden: set[str]
    eye_m: np.ndarray | None
    target_m: np.ndarray | None

    def shown(self, path: str) -> bool:
        """Whether ``path`` is drawn with a visible material and neither it nor a parent is hidden."""
        if self.opacity.get(path, 0.0) <= 0.0:
            return False
        parts = path.split("/")
        return not any("/".join(parts[:k]) in self.hidden for k in range(2, len(parts) + 1))


def commands(html: str) -> list[dict]:
    """The Meshcat commands a static HTML page replays, in order."""
    blobs = re.findall(r'octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [
        msgpack.unpackb(base64.b64decode(b), raw=False, strict_map_key=False, ext_hook=lambda c, d: None) for b in blobs
    ]


def _three_to_world(v) -> np.ndarray:
    x, y, z = (float(c) for c in v)
    return np.array([x, -z, y])  # three.js is y up; Drake's world z up


def read_scene(html: str) -> DrawnScene:
    """Replay ``html``'s commands into a ``DrawnScene`` (three.js' default material opacity is 1)."""
    opacity, position, hidden = {}, {}, set()
    eye = target = None
    for c in commands(html):
        kind, path = c.get("type"), c.get("path", "")
        if kind == "set_object":
            materials = c["object"].get("materials") or [{}]
            opacity[path] = min(float(m.get("opacity", 1.0)) for m in materials)
        elif kind == "set_transform" and isinstance(c.get("matrix"), list):
            position[path] = np.asarray(c["matrix"][12:15], dtype=float)
        elif kind == "set_property" and c["property"] == "visible":
            (hidden.discard if c["value"] else hidden.add)(path)
        elif kind == "set_property" and path == "/Cameras/default/rotated/<object>" and c["property"] == "position":
            eye = _three_to_world(c["value"])
        elif kind == "set_target":
            target = _three_to_world(c["value"])
        elif kind == "delete":
            for table in (opacity, position):
                for p in [p for p in table if p == path or p.startswith(path + "/")]:
                    del table[p]
    return DrawnScene(opacity, position, hidden, eye, target)
