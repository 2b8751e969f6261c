"""``calib gamut --view3d``: the 3-D CIELAB view, its surfaces, the PNG, the page in Chromium.

The surfaces are checked against independent paths (colour-science for the reference,
LittleCMS for the profile, the gamut report's volume); the page is loaded in headless
Chromium with no host resolvable, as the verification report is
(``tests/calib/test_html_report.py``): no console message, no request, a picture at desktop
and phone widths, and a drag (pointer events dispatched by a script added to the page
under test) that turns it.
"""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import io
import json
import os
import re
import select
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative
from calib.gamut.mesh import volume_Lab_mesh
from calib.gamut.view3d import (
    DEFAULT_ANGLE,
    cube_face_grids,
    display_surface,
    profile_surface,
    reference_surface,
)
from tests.calib.test_html_report import CHROMIUM, _chromium, _console, _distinct_colours, _report
from tests.helpers import run_calib_in_process

pytestmark = pytest.mark.lcms

REF = Path("/usr/share/color/argyll/ref")


def _profile(name: str) -> Path:
    path = REF / name
    if not path.exists():
        pytest.fail(f"{path} is missing (apt-get install argyll)")
    return path


@pytest.fixture(scope="module")
def browser() -> str:
    if shutil.which(CHROMIUM) is None:
        pytest.fail("chromium is not installed (apt-get install chromium; .ci/run installs it)")
    return CHROMIUM


def _triangles(n: int) -> np.ndarray:
    """Two triangles per quad of each face grid (indices into the (6, n, n) points), outward.

    Faces 1, 3, 5 (channel at 1) face out as their grids run; faces 0, 2, 4 are turned.
    """
    index = np.arange(6 * n * n).reshape(6, n, n)
    index[0::2] = index[0::2].transpose(0, 2, 1)
    a, b = index[:, :-1, :-1], index[:, 1:, :-1]
    c, d = index[:, 1:, 1:], index[:, :-1, 1:]
    return np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )


def test_the_reference_surface_is_its_colourspace_in_cielab():
    import colour

    surface = reference_surface("srgb", 5)
    grids = cube_face_grids(5)
    space = colour.RGB_COLOURSPACES["sRGB"]
    XYZ = colour.RGB_to_XYZ(
        grids, space, illuminant=colour.XYZ_to_xy(np.asarray(D50_XYZ)),
        chromatic_adaptation_transform="Bradford",
    )  # fmt: skip
    expected = XYZ_to_Lab_relative(XYZ, D50_XYZ)
    # colour-science rounds its sRGB matrix and D50 (as xy) differently: 0.02 apart
    assert np.abs(surface.Lab - expected).max() < 0.05
    assert surface.title == "sRGB"


def test_the_profile_surface_is_the_gamut_the_report_measures():
    """Display P3 read by LittleCMS from ArgyllCMS's profile, against colour-science's P3."""
    from calib.gamut import gamut_report
    from calib.verification.expected import reference_RGB_to_PCS

    display = profile_surface(_profile("DisplayP3.icm"))
    # the same code values, decoded as Display P3 encodes them (the sRGB curve)
    reference = display_surface(lambda RGB: reference_RGB_to_PCS("display-p3", RGB), "P3")
    assert np.abs(display.Lab - reference.Lab).max() < 0.5
    n = display.Lab.shape[1]
    volume = abs(volume_Lab_mesh(display.Lab.reshape(-1, 3), _triangles(n)))
    report = gamut_report(_profile("DisplayP3.icm"), "srgb")
    assert volume == pytest.approx(report["volume_cubic_lab"], rel=0.02)


def test_png_still(tmp_path):
    from PIL import Image

    out = tmp_path / "p3.png"
    result = run_calib_in_process(
        "gamut", str(_profile("DisplayP3.icm")), "--view3d", str(out), "--json"
    )
    assert result.returncode == 0, result.stderr
    assert '"view3d": "' in result.stdout
    with Image.open(out) as image:
        assert image.format == "PNG" and image.size == (700, 650)
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    assert len(np.unique(pixels[::5], axis=0)) > 500  # the coloured solid, not blank
    turned = tmp_path / "turned.png"
    result = run_calib_in_process(
        "gamut", str(_profile("DisplayP3.icm")), "--view3d", str(turned), "--view3d-angle", "60,10"
    )
    assert result.returncode == 0, result.stderr
    with Image.open(turned) as image:
        other = np.asarray(image.convert("RGB")).reshape(-1, 3)
    assert np.mean(np.any(other != pixels, axis=1)) > 0.05  # another angle, another picture


def _page(tmp_path: Path, profile: str = "DisplayP3.icm", vs: str = "srgb") -> Path:
    out = tmp_path / "view.html"
    result = run_calib_in_process("gamut", str(_profile(profile)), "--vs", vs, "--view3d", str(out))
    assert result.returncode == 0, result.stderr
    assert f"3-D view       {out}" in result.stdout
    return out


def test_html_page_is_self_contained_and_small(tmp_path):
    text = _page(tmp_path).read_text(encoding="utf-8")
    assert len(text.encode()) < 60_000
    assert "http://" not in text and "https://" not in text
    assert not re.search(r"""(src|href)\s*=""", text, re.IGNORECASE)
    assert "url(" not in text and "@import" not in text and "<link" not in text
    assert text.count("<script") == 2  # the data (JSON) and the renderer, both inline
    assert "<canvas" in text


def _dom(page: Path, profile_dir: Path) -> str:
    """The page's DOM after its scripts ran (headless Chromium, no host resolvable)."""
    result = subprocess.run(
        [CHROMIUM, "--headless", "--disable-gpu", "--no-sandbox", "--no-first-run",
         f"--user-data-dir={profile_dir}", "--host-resolver-rules=MAP * ~NOTFOUND",
         "--virtual-time-budget=2000", "--window-size=1280,1000", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


@pytest.mark.parametrize("width", [1280, 390])
def test_chromium_draws_the_page_offline(browser, tmp_path, width):
    page = _page(tmp_path)
    shot = tmp_path / "still.png"
    stderr, requested = _chromium(page, shot, width, tmp_path / "profile")
    assert _console(stderr) == []
    assert requested == []
    distinct, white_share = _distinct_colours(shot)
    assert distinct > 200 and white_share < 0.97


#: The browser itself: Debian's ``/usr/bin/chromium`` is a script that would not pass the
#: DevTools pipe on.
CHROMIUM_BINARY = "/usr/lib/chromium/chromium"


class _DevTools:
    """Headless Chromium driven over the DevTools protocol on a pipe (its fds 3 and 4).

    Mouse and key events sent this way are the browser's own input (trusted), as a
    person's are; every event the page's session reports is kept (console, exceptions,
    log entries, requests).
    """

    def __init__(self, profile_dir: Path, width: int) -> None:
        to_browser, self._writer = os.pipe()
        self._reader, from_browser = os.pipe()

        def pipes() -> None:  # in the child: fd 3 reads our commands, fd 4 writes answers
            inherited = os.dup(to_browser), os.dup(from_browser)
            os.dup2(inherited[0], 3)
            os.dup2(inherited[1], 4)

        self._browser = subprocess.Popen(
            [CHROMIUM_BINARY, "--headless", "--disable-gpu", "--no-sandbox", "--no-first-run",
             f"--user-data-dir={profile_dir}", "--host-resolver-rules=MAP * ~NOTFOUND",
             "--remote-debugging-pipe", f"--window-size={width},900", "about:blank"],
            preexec_fn=pipes, close_fds=False, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        os.close(to_browser)
        os.close(from_browser)
        self._buffer, self._id, self.events = b"", 0, []
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        attached = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})
        self.session = attached["sessionId"]
        for domain in ("Runtime", "Page", "Network", "Log"):
            self.send(f"{domain}.enable", session=True)

    def send(self, method: str, params: dict | None = None, session: bool = False) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = self.session
        os.write(self._writer, json.dumps(message).encode() + b"\0")
        number = self._id
        answer = self.wait(lambda m: m.get("id") == number)
        assert "error" not in answer, answer
        return answer["result"]

    def wait(self, wanted, timeout_s: float = 30.0) -> dict:
        deadline = time.monotonic() + timeout_s
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                message = json.loads(raw)
                if "method" in message:
                    self.events.append(message)
                if wanted(message):
                    return message
            left = deadline - time.monotonic()
            ready, _, _ = select.select([self._reader], [], [], max(left, 0.0))
            assert ready, "Chromium did not answer in time"
            chunk = os.read(self._reader, 1 << 20)
            assert chunk, "Chromium closed the pipe"
            self._buffer += chunk

    def open(self, page: Path) -> None:
        self.send("Page.navigate", {"url": page.as_uri()}, session=True)
        self.wait(lambda m: m.get("method") == "Page.loadEventFired")

    def evaluate(self, expression: str):
        params = {"expression": expression, "returnByValue": True}
        return self.send("Runtime.evaluate", params, session=True)["result"].get("value")

    def screenshot(self) -> np.ndarray:
        from PIL import Image

        data = base64.b64decode(self.send("Page.captureScreenshot", session=True)["data"])
        with Image.open(io.BytesIO(data)) as image:
            return np.asarray(image.convert("RGB"))

    def mouse(self, kind: str, x: float, y: float, buttons: int) -> None:
        params = {"type": kind, "x": x, "y": y, "button": "left", "buttons": buttons}
        self.send("Input.dispatchMouseEvent", {**params, "clickCount": 1}, session=True)

    def key(self, key: str, code: int) -> None:
        for kind in ("keyDown", "keyUp"):
            params = {"type": kind, "key": key, "code": key, "windowsVirtualKeyCode": code}
            self.send("Input.dispatchKeyEvent", params, session=True)

    def close(self) -> None:
        with contextlib.suppress(OSError, AssertionError):
            self.send("Browser.close")
        try:
            self._browser.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self._browser.kill()
            self._browser.wait()
        os.close(self._writer)
        os.close(self._reader)


@pytest.mark.parametrize("width", [1280, 390])
def test_a_mouse_drag_and_the_arrow_keys_turn_the_view(browser, tmp_path, width):
    page = _page(tmp_path)
    tools = _DevTools(tmp_path / "profile", width)
    try:
        tools.open(page)
        angle = "document.querySelector('canvas').getAttribute('data-angle')"
        assert tools.evaluate(angle) == f"{DEFAULT_ANGLE[0]:.0f},{DEFAULT_ANGLE[1]:.0f}"
        box = tools.evaluate(
            "(function () { var b = document.querySelector('canvas').getBoundingClientRect();"
            " return [b.left, b.top, b.width, b.height]; })()"
        )
        before = tools.screenshot()
        x, y = box[0] + box[2] / 2, box[1] + box[3] / 2
        tools.mouse("mousePressed", x, y, 1)
        for step in range(1, 6):  # 150 px right and 40 px down, in five moves
            tools.mouse("mouseMoved", x + 30 * step, y + 8 * step, 1)
        tools.mouse("mouseReleased", x + 150, y + 40, 0)
        assert tools.evaluate(angle) == "31,48"  # at 0.01 rad a pixel: 86° and 23° more
        after = tools.screenshot()
        assert np.mean(np.any(before != after, axis=-1)) > 0.02  # the picture moved
        tools.evaluate("document.querySelector('canvas').focus()")
        tools.key("ArrowRight", 39)
        assert tools.evaluate(angle) == "37,48"  # 0.1 rad more
        methods = {event["method"] for event in tools.events}
        assert "Page.loadEventFired" in methods  # the session's events are seen at all
        quiet = {"Runtime.consoleAPICalled", "Runtime.exceptionThrown", "Log.entryAdded"}
        assert not methods & quiet, [e for e in tools.events if e["method"] in quiet]
        requested = [
            e["params"]["request"]["url"]
            for e in tools.events
            if e["method"] == "Network.requestWillBeSent"
        ]
        assert requested == [page.as_uri()]  # the page itself, nothing else
    finally:
        tools.close()


def test_a_script_error_in_the_page_is_seen(browser, tmp_path):
    """Control: the console check sees the renderer fail (its data broken)."""
    page = _page(tmp_path)
    broken = tmp_path / "broken.html"
    text = page.read_text(encoding="utf-8")
    broken.write_text(text.replace('{"n":', '{"n"::', 1))
    stderr, _ = _chromium(broken, tmp_path / "b.png", 800, tmp_path / "profile")
    assert any("SyntaxError" in line for line in _console(stderr))
    tools = _DevTools(tmp_path / "profile2", 800)  # and so does the DevTools session
    try:
        tools.open(broken)
        tools.evaluate("1")  # every event of the load has arrived before this answer
        thrown = [e for e in tools.events if e["method"] == "Runtime.exceptionThrown"]
        assert "SyntaxError" in json.dumps(thrown)
    finally:
        tools.close()


def test_the_verification_report_embeds_the_view(browser, tmp_path):
    from calib.verification.expected import ProfileColour
    from calib.verification.html import render_html, write_html_report
    from calib.verification.report import gamut_section
    from profiles.icc import read_profile

    colour = ProfileColour(read_profile(_profile("DisplayP3.icm")), "P3")
    section = gamut_section(colour, "srgb")
    assert section.to_json().keys() == {"display_xy", "reference", "reference_xy",
                                        "display_white_xy"}  # fmt: skip
    plain = _report()
    report = dataclasses.replace(plain, gamut=section)
    text = render_html(report)
    assert text.count("<canvas") == 1 and text.count("<script") == 2
    assert "DisplayP3 color profile" in text  # the profile's description names the wireframe
    added = len(text.encode()) - len(render_html(plain).encode())
    assert 10_000 < added < 60_000
    page = write_html_report(tmp_path / "report.html", report)
    for width in (1280, 390):
        stderr, requested = _chromium(page, tmp_path / f"r{width}.png", width, tmp_path / "p")
        assert _console(stderr) == [] and requested == []
    assert 'data-angle="-55,25"' in _dom(page, tmp_path / "dom")


def test_bad_view3d_options_are_one_line_errors(tmp_path):
    profile = str(_profile("DisplayP3.icm"))
    cases = [
        (["--view3d", str(tmp_path / "view.svg")], "writes .png or .html, not '.svg'"),
        (["--view3d", str(tmp_path / "missing" / "v.html")], "cannot write the 3-D view"),
        (["--view3d", str(tmp_path / "missing" / "v.png")], "cannot write the 3-D view"),
        (["--view3d", str(tmp_path / "v.html"), "--view3d-angle", "10,200"], "elevation"),
        (["--view3d", str(tmp_path / "v.html"), "--view3d-angle", "east"], "AZIMUTH,ELEVATION"),
    ]
    for args, words in cases:
        result = run_calib_in_process("gamut", profile, *args)
        assert result.returncode == 1, (args, result.stdout)
        assert words in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert not list(tmp_path.iterdir())  # nothing written, no temporary file left
