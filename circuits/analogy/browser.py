"""The analogy page in a real browser: headless chromium driven by selenium.

What the browser test (``tests/test_browser.py``) and the documentation's screenshots
(``docs/screenshots.py``) share: start Debian's chromium with a fixed window, load a page
from disk with the network blocked, click an element where a user could click it, open
every subcircuit box, read the console and the resources the page asked for, save a PNG.
The page's contract itself (which elements, highlighting, overlaps) is checked by the test.

selenium (the ``browser`` extra) is imported only inside :func:`start`, so importing this
module costs nothing; chromium and chromedriver are Debian's ``chromium`` and
``chromium-driver`` packages.
"""
from __future__ import annotations

import base64
import os
import shutil
from pathlib import Path
from typing import Any

from ..errors import CircuitError
from ..fileio import write_atomic

#: The fixed window [CSS px]: the same layout, hence the same screenshot, on every machine.
WINDOW = (1400, 1000)
#: Browser executables tried in order (Debian's name first).
BROWSERS = ("chromium", "chromium-browser", "google-chrome")

#: JavaScript: whether an element is drawn (every ancestor displayed, visible, not fully
#: transparent, a non-empty box). Chromium's ``checkVisibility`` is no help here: it calls
#: an SVG group inside a ``display: none`` group visible.
SHOWN = """
const shown = (e) => {
  for (let a = e; a; a = a.parentElement) {
    const s = getComputedStyle(a);
    if (s.display === "none" || s.opacity === "0") return false;
  }
  if (getComputedStyle(e).visibility !== "visible") return false;
  const r = e.getBoundingClientRect();
  return r.width > 0 || r.height > 0;
};
"""

#: JavaScript: ``isdClick(element, selector)`` clicks an element as a user would, in one
#: round trip: find a point of its box where it
#: is on top (``document.elementFromPoint``, chromium's own hit test, finds the element or
#: one of its children there; a grid is scanned because a symbol's centre is often empty),
#: and dispatch there, to what is on top, the events of a hover and a click. Returns the
#: point [CSS px], or null when no point reaches the element. (Trusted input through CDP
#: reaches the same target but takes five round trips, ~0.1 s a click here.)
CLICK = """
const isdClick = (el, sel) => {
el.scrollIntoView({block: "center", inline: "center"});
const r = el.getBoundingClientRect();
if (r.width <= 0 && r.height <= 0) return null;
const n = 12, order = [[0.5, 0.5]];
for (let i = 0; i < n; i++) for (let j = 0; j < n; j++) order.push([(i + 0.5) / n, (j + 0.5) / n]);
for (const [fx, fy] of order) {
  const x = r.left + fx * r.width, y = r.top + fy * r.height;
  const hit = document.elementFromPoint(x, y);
  if (!hit || hit.closest(sel) !== el) continue;
  const at = {bubbles: true, cancelable: true, composed: true, view: window, clientX: x,
              clientY: y, button: 0, isPrimary: true, pointerType: "mouse"};
  for (const type of ["pointerover", "mouseover", "pointermove", "mousemove", "pointerdown",
                      "mousedown", "pointerup", "mouseup", "click"]) {
    const Event = type.startsWith("pointer") ? PointerEvent : MouseEvent;
    hit.dispatchEvent(new Event(type, {...at, buttons: type.endsWith("down") ? 1 : 0}));
  }
  return [x, y];
}
return null;
};
"""

#: Every subcircuit box whose expansion is hidden, outermost first (document order puts a
#: box before the boxes of its expansion).
_CLOSED_BOXES = SHOWN + """
return [...document.querySelectorAll("g.inst")].filter(box => {
  const svg = box.closest("svg");
  const exp = svg && svg.querySelector('g.expansion[data-inst="' + CSS.escape(box.dataset.inst) + '"]');
  return shown(box) && exp && !shown(exp);
});
"""


class BrowserUnavailable(CircuitError, RuntimeError):
    """chromium, chromedriver or selenium is missing, or an element cannot be clicked."""


def executables() -> tuple[str | None, str | None]:
    """The paths of the browser and of chromedriver (None where absent)."""
    browser = next((p for p in map(shutil.which, BROWSERS) if p), None)
    return browser, shutil.which("chromedriver")


def unavailable() -> str | None:
    """Why the browser cannot run here (what to install), or None if it can."""
    browser, driver = executables()
    missing = []
    if browser is None:
        missing.append("chromium (apt-get install chromium)")
    if driver is None:
        missing.append("chromedriver (apt-get install chromium-driver)")
    try:
        import selenium  # noqa: F401  (only whether it imports)
    except ImportError:
        missing.append("selenium (pip install 'isd-circuits[browser]')")
    return "not installed: " + ", ".join(missing) if missing else None


def start(width: int = WINDOW[0], height: int = WINDOW[1]) -> Any:
    """Start headless chromium with a fixed window, its console logged and the network
    blocked; returns the selenium WebDriver (call ``.quit()`` when done).

    Parameters
    ----------
    width, height : int
        The window [CSS px].

    Raises
    ------
    BrowserUnavailable
        Something is not installed (the message says what).
    """
    reason = unavailable()
    if reason:
        raise BrowserUnavailable(f"the browser cannot start: {reason}")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser, driver_path = executables()
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    # --no-sandbox: CI runs as root in a container, where chromium's sandbox cannot start
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                f"--window-size={width},{height}", "--force-device-scale-factor=1",
                "--hide-scrollbars", "--no-first-run", "--disable-extensions"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # an explicit chromedriver: selenium must not go looking for (or download) one
    driver = webdriver.Chrome(options=options, service=Service(driver_path))
    # the page promises no network access: a request would stay visible in the resource
    # timing entries (network_requests) but reach nothing
    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd("Network.setBlockedURLs",
                           {"urls": ["http://*", "https://*", "ws://*", "wss://*", "ftp://*"]})
    return driver


def load(driver: Any, path: str | os.PathLike) -> None:
    """Open the page at ``path`` (a file) and wait until it has loaded; the console log
    of the previous page is read and discarded first."""
    driver.get_log("browser")
    driver.get(Path(path).resolve().as_uri())     # returns once the load event has fired


def console_errors(driver: Any) -> list[str]:
    """The console messages of level SEVERE since the last call (uncaught exceptions,
    ``console.error``, failed loads); reading them empties the log."""
    return [e["message"] for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def network_requests(driver: Any) -> list[str]:
    """The URLs the page requested that are not inside the file (not ``data:``, ``blob:``,
    ``about:``, ``file:`` or ``#…``)."""
    urls = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name);")
    local = ("data:", "blob:", "about:", "file:")
    return [u for u in urls if not u.startswith(local)]


def click(driver: Any, element: Any, selector: str = "*") -> None:
    """Hover and click ``element`` at a point where it is on top, as a user would.

    Parameters
    ----------
    selector : str
        The CSS selector the element answers to (``g.el``, ``g.inst``): a point counts
        when the topmost thing there has ``element`` as its closest match of ``selector``.

    Raises
    ------
    BrowserUnavailable
        No point of the element's box reaches it (hidden, covered or empty).
    """
    if driver.execute_script(CLICK + "return isdClick(arguments[0], arguments[1]);",
                             element, selector) is None:
        raise BrowserUnavailable(f"cannot click {describe(driver, element)}: no point of its "
                                 "box reaches it (hidden, covered by another, or empty)")


def describe(driver: Any, element: Any) -> str:
    """A short name of a page element: tag, class, data-el/data-inst, its view."""
    return driver.execute_script(
        "const e = arguments[0], svg = e.closest('svg');"
        "let s = e.tagName.toLowerCase();"
        "if (e.getAttribute('class')) s += '.' + e.getAttribute('class').trim().split(/\\s+/).join('.');"
        "for (const a of ['data-el', 'data-inst']) if (e.hasAttribute(a)) s += `[${a}=${e.getAttribute(a)}]`;"
        "if (svg && svg.dataset.view) s += ` in view ${svg.dataset.view}`;"
        "return s;", element)


def open_expansions(driver: Any, limit: int = 1000) -> int:
    """Click every subcircuit box whose expansion is hidden, nested ones after their
    parents, until all are shown; returns the number of boxes opened.

    Raises
    ------
    BrowserUnavailable
        A box cannot be clicked, or a click leaves its expansion hidden.
    """
    opened = 0
    while boxes := driver.execute_script(_CLOSED_BOXES):
        box = boxes[0]
        click(driver, box, "g.inst")
        if box in driver.execute_script(_CLOSED_BOXES):
            raise BrowserUnavailable(f"clicking {describe(driver, box)} does not show its "
                                     "expansion")
        opened += 1
        if opened >= limit:
            raise BrowserUnavailable(f"more than {limit} subcircuit boxes to open")
    return opened


def screenshot(driver: Any, path: str | os.PathLike, around: str | None = None,
               margin: float = 12.0) -> Path:
    """Save a PNG of the whole page (beyond the window, as far as the content reaches), or
    of the part around some elements; returns the path written.

    Parameters
    ----------
    around : str, optional
        A CSS selector: the picture is the smallest box holding every element it matches
        (e.g. ``svg[data-view], #reading``), widened by ``margin`` [CSS px].
    """
    size = driver.execute_cdp_cmd("Page.getLayoutMetrics", {})["cssContentSize"]
    clip = {"x": 0, "y": 0, "width": size["width"], "height": size["height"]}
    if around is not None:
        box = driver.execute_script("""
            const rs = [...document.querySelectorAll(arguments[0])].map(e => e.getBoundingClientRect())
              .filter(r => r.width > 0 && r.height > 0);
            if (!rs.length) return null;
            const x = Math.min(...rs.map(r => r.left)), y = Math.min(...rs.map(r => r.top));
            return [x + scrollX, y + scrollY, Math.max(...rs.map(r => r.right)) - x,
                    Math.max(...rs.map(r => r.bottom)) - y];""", around)
        if box is None:
            raise BrowserUnavailable(f"nothing on the page matches {around!r}")
        x, y = max(box[0] - margin, 0), max(box[1] - margin, 0)
        clip = {"x": x, "y": y, "width": min(box[2] + 2 * margin, size["width"] - x),
                "height": min(box[3] + 2 * margin, size["height"] - y)}
    shot = driver.execute_cdp_cmd("Page.captureScreenshot", {
        "format": "png", "captureBeyondViewport": True, "clip": {**clip, "scale": 1}})
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, base64.b64decode(shot["data"]))
    return out
