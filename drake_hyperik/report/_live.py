"""The page of a live Meshcat session with its controls panel open and a legend.

Drake's Meshcat page starts with the controls (sliders, buttons, the scene
tree) folded under "Open Controls", and pydrake has no call to unfold them
(meshcat-dev/meshcat#169 asks for one) nor to add HTML.  ``live_page`` writes
a copy of the page the session serves, made to connect to that session from
anywhere (its script and WebSocket addressed absolutely), that opens the
controls (``viewer.gui.open()``, dat.GUI's call) and carries a legend box.  A
Drake whose page no longer has the three places it edits gets None: the
session's own URL still works, with the controls folded.
"""

from __future__ import annotations

import urllib.request
from collections.abc import Sequence
from pathlib import Path

from drake_hyperik.report._views import with_legend

_SCRIPT = 'src="cas-v1/'
_CONNECT = "url = location.toString();"
_VIEWER = 'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'


def live_page(
    meshcat, out_file: str | Path, legend: Sequence[tuple[str, tuple[float, float, float]]], *, title: str = ""
) -> Path | None:
    """Write the session's page with the controls open and ``legend``; None if Drake's page has changed.

    Args:
        meshcat: The live ``Meshcat`` (its server serves the page and the script).
        out_file: The HTML file to write.
        legend: ``(label, rgb)`` rows of the legend box.
        title: The legend's title.
    """
    url = meshcat.web_url()
    try:
        with urllib.request.urlopen(url, timeout=10) as response:
            page = response.read().decode()
    except OSError:
        return None
    if not all(anchor in page for anchor in (_SCRIPT, _CONNECT, _VIEWER)):
        return None
    page = page.replace(_SCRIPT, f'src="{url}/cas-v1/')
    page = page.replace(_CONNECT, f'url = "{meshcat.ws_url()}";')
    page = page.replace(_VIEWER, _VIEWER + "\n    viewer.gui.open();  // the controls unfolded: the sliders show")
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(with_legend(page, legend, title=title))
    return out_file
