"""The live session's page (report.live): the controls open, the session's script and socket, a legend."""

import urllib.request

from pydrake.geometry import Meshcat

import drake_hyperik.report._live as live


def test_the_page_unfolds_the_controls_and_connects_to_the_session(tmp_path):
    """The page calls ``viewer.gui.open()`` once the viewer exists, loads the session's script and opens its socket."""
    meshcat = Meshcat()
    page = live.live_page(meshcat, tmp_path / "p.html", [("arm", (0.9, 0.4, 0.1))], title="t")
    assert page is not None
    text = page.read_text()
    assert text.index("viewer.gui.open()") > text.index("new MeshCat.Viewer(")
    src = text[text.index(f'src="{meshcat.web_url()}/cas-v1/') + 5 :].split('"')[0]
    with urllib.request.urlopen(src, timeout=10) as r:
        assert b"MeshCat" in r.read()
    assert f'url = "{meshcat.ws_url()}";' in text and "location.toString()" not in text
    assert "hyperik-legend" in text and ">arm</div>" in text


def test_a_page_without_the_places_it_edits_gives_none(tmp_path, monkeypatch):
    """If Drake's page no longer has the lines it edits, nothing is written and None says so."""

    class Page:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def read(self):
            return b"<html><body>another viewer</body></html>"

    monkeypatch.setattr(live.urllib.request, "urlopen", lambda url, timeout: Page())
    assert live.live_page(Meshcat(), tmp_path / "p.html", []) is None
    assert not (tmp_path / "p.html").exists()
