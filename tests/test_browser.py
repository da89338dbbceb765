"""The analogy page in a real browser (issue 22, item 4): headless chromium via selenium.

For a page and its mobility netlist, :func:`check_page` checks the page contract of issue 22:
no console error and no network request; each element key exactly once in each of the three
views (the mechanical view without the ``#unread`` ones) and a row of the correspondence
table; a user subcircuit's elements inside the expansion of its box (in the mechanism and the
circuit; the dual, written flat, may draw them flat), the box showing and hiding it on
click; a click on an element highlights all its counterparts and nothing else and writes its
reading; no two visible element symbols intersect, nor leave their drawing, once every box
is open. The expected keys come from the netlist (:func:`expected`), not from the page.

The harness is proven on a hand-made contract page (``tests/data/browser_contract.html``)
and on broken copies of it, one per check; then it runs on the real page of every bundled
netlist. One browser per module (per xdist worker). A PNG of each page is saved into
``$ISD_ARTEFACTS/browser`` (default: pytest's temporary directory). Without chromium,
chromedriver or selenium the tests skip, unless ``ISD_REQUIRE_BROWSER=1`` (CI).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from circuits import parse_file
from circuits.analogy import browser as br

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
NETLISTS = sorted((ROOT / "netlists").glob("*.net"))
VIEWS = ("mechanical", "mobility", "force-voltage")
#: The views that must draw a user subcircuit's instance as a box holding its elements.
HIERARCHICAL = ("mechanical", "mobility")
#: Netlists with more keys than this get a sample of SAMPLE clicks instead of one per key.
ALL_CLICKS, SAMPLE = 12, 8
#: Float noise of getBoundingClientRect [CSS px]: boxes that merely touch do not intersect.
EPS = 0.01


@dataclass(frozen=True)
class Expected:
    """What the page of a netlist must show, from the netlist alone.

    Attributes
    ----------
    keys : frozenset of str
        Element keys of the flattened mobility netlist; an instance of a two-port of
        ``netlists/lib/twoports.lib`` is one key (its name), its inside none.
    scope : dict of str to str
        Key → the innermost user-subcircuit instance holding it (``""`` at top level).
    """

    keys: frozenset[str]
    scope: dict[str, str]


def expected(netlist) -> Expected:
    """The keys and scopes the page of ``netlist`` must draw."""
    bundled = {s.name for s in netlist.subckts if Path(s.loc.path).name == "twoports.lib"}
    subckt = {i.name: i.subckt for i in netlist.instances}
    scope: dict[str, str] = {}
    for e in netlist.elements:
        key, where = e.key, e.scope
        parts = e.scope.split(".") if e.scope else []
        for n in range(1, len(parts) + 1):
            if subckt[".".join(parts[:n])] in bundled:   # the outermost two-port stands for it
                key, where = ".".join(parts[:n]), ".".join(parts[:n - 1])
                break
        scope[key] = where
    return Expected(frozenset(scope), scope)


# what one view draws: each g.el's key, the instance of its closest expansion, and the
# subcircuit boxes and expansions of that svg
_STRUCTURE = br.SHOWN + """
const views = {};
for (const name of arguments[0]) {
  const svgs = document.querySelectorAll('svg[data-view="' + name + '"]');
  const svg = svgs[0];
  views[name] = {count: svgs.length, els: [], boxes: [], expansions: []};
  if (!svg) continue;
  for (const g of svg.querySelectorAll("g.el")) {
    const exp = g.parentElement.closest("g.expansion");
    views[name].els.push([g.dataset.el || "", exp ? exp.dataset.inst : ""]);
  }
  for (const b of svg.querySelectorAll("g.inst")) views[name].boxes.push(b.dataset.inst);
  for (const x of svg.querySelectorAll("g.expansion"))
    views[name].expansions.push([x.dataset.inst, shown(x)]);
}
const attr = sel => [...document.querySelectorAll(sel)].map(e => e.dataset.el);
return {views, unread: attr("#unread li[data-el]"), rows: attr("tr[data-el]"),
        reading: !!document.getElementById("reading")};
"""

# after a click on key arguments[0]: who lacks the class hl, who has it wrongly, #reading
_HIGHLIGHT = """
const key = arguments[0];
const want = new Set(document.querySelectorAll('[data-el="' + CSS.escape(key) + '"]'));
const name = e => {
  const svg = e.closest("svg");
  return e.tagName.toLowerCase() + "[data-el=" + (e.dataset.el ?? "") + "]"
    + (svg ? " in view " + svg.dataset.view : "");
};
const hl = [...document.querySelectorAll(".hl")];
return {missing: [...want].filter(e => !e.classList.contains("hl")).map(name),
        extra: hl.filter(e => !want.has(e)).map(name),
        reading: (document.getElementById("reading") || {}).textContent || ""};
"""

# per view: the visible g.el boxes, pairs that intersect, boxes outside their svg
_GEOMETRY = br.SHOWN + """
const out = {};
for (const svg of document.querySelectorAll("svg[data-view]")) {
  const s = svg.getBoundingClientRect();
  const els = [...svg.querySelectorAll("g.el")].filter(shown)
    .map(g => [g.dataset.el || "(aux)", g.getBoundingClientRect()])
    .filter(([, r]) => r.width > 0 || r.height > 0);
  const pairs = [], outside = [];
  for (let i = 0; i < els.length; i++) {
    const [a, r] = els[i];
    if (r.left < s.left - 1 || r.top < s.top - 1 || r.right > s.right + 1 || r.bottom > s.bottom + 1)
      outside.push(a);
    for (let j = i + 1; j < els.length; j++) {
      const [b, q] = els[j];
      const w = Math.min(r.right, q.right) - Math.max(r.left, q.left);
      const h = Math.min(r.bottom, q.bottom) - Math.max(r.top, q.top);
      if (w > arguments[0] && h > arguments[0]) pairs.push([a, b, w, h]);
    }
  }
  out[svg.dataset.view] = {shown: els.length, pairs, outside};
}
return out;
"""

# the subcircuit boxes of a view that are shown
_BOXES = br.SHOWN + """return [...document.querySelectorAll('svg[data-view="' + arguments[0]
  + '"] g.inst')].filter(shown).map(b => b.dataset.inst);"""
# click the box of instance arguments[1] in view arguments[0]: whether its expansion shows
_CLICK_BOX = br.SHOWN + br.CLICK + """
const svg = document.querySelector('svg[data-view="' + arguments[0] + '"]');
const q = s => svg.querySelector(s + '[data-inst="' + CSS.escape(arguments[1]) + '"]');
if (isdClick(q("g.inst"), "g.inst") === null) return null;
return shown(q("g.expansion"));
"""
# click key arguments[1] in view arguments[0], then what _HIGHLIGHT reads (null: no point
# of the element can be clicked)
_CLICK_KEY = br.CLICK + """
const el = document.querySelector('svg[data-view="' + arguments[0] + '"] g.el[data-el="'
  + CSS.escape(arguments[1]) + '"]');
if (isdClick(el, "g.el") === null) return null;
""" + _HIGHLIGHT.replace("const key = arguments[0];", "const key = arguments[1];")


def _fail(problems: list[str], what: str) -> None:
    if problems:
        shown = "\n  ".join(problems[:20])
        more = f"\n  ... and {len(problems) - 20} more" if len(problems) > 20 else ""
        raise AssertionError(f"{what}:\n  {shown}{more}")


def _console(driver, when: str) -> None:
    _fail([f"console error: {m}" for m in br.console_errors(driver)], f"console errors {when}")


def _structure(driver, exp: Expected) -> set[str]:
    """Each key once per view, in the expansion of its instance; returns the unread keys."""
    s = driver.execute_script(_STRUCTURE, list(VIEWS))
    problems = []
    unread = set(s["unread"])
    problems += [f"#unread lists {k!r}, which is not an element of the netlist"
                 for k in sorted(unread - exp.keys)]
    if not s["reading"]:
        problems.append("no <div id=\"reading\">")
    problems += [f"no row tr[data-el={k}] in the correspondence table"
                 for k in sorted(exp.keys - set(s["rows"]))]
    for view in VIEWS:
        v = s["views"][view]
        if v["count"] != 1:
            problems.append(f"{v['count']} svg[data-view={view}] (one expected)")
            continue
        want = exp.keys - unread if view == "mechanical" else exp.keys
        boxes = set(v["boxes"])
        # the netlist's hierarchy is the drawing's in the mechanism and the circuit; the
        # dual is written flat from the mechanics (dual.py), so its boxes are optional
        nested = view in HIERARCHICAL or bool(boxes)
        drawn: dict[str, int] = {}
        for key, inside in v["els"]:
            if not key:
                continue        # an auxiliary element of the dual (g.el.aux, data-el="")
            drawn[key] = drawn.get(key, 0) + 1
            if nested and key in exp.scope and inside != exp.scope[key]:
                problems.append(f"{view} view: {key!r} is in the expansion of {inside!r}, "
                                f"not of {exp.scope[key]!r}")
        problems += [f"{view} view: element {k!r} is not drawn" for k in sorted(want - set(drawn))]
        problems += [f"{view} view: {k!r} is drawn but is not an element of the netlist"
                     + (" (it is listed as unread)" if k in unread else "")
                     for k in sorted(set(drawn) - want)]
        problems += [f"{view} view: element {k!r} is drawn {n} times (once expected)"
                     for k, n in sorted(drawn.items()) if n > 1]
        needed = {exp.scope[k] for k in drawn if nested and k in exp.scope and exp.scope[k]}
        needed |= {".".join(i.split(".")[:n]) for i in needed for n in range(1, i.count(".") + 1)}
        problems += [f"{view} view: no box g.inst[data-inst={i}] for subcircuit instance {i!r}"
                     for i in sorted(needed - boxes)]
        problems += [f"{view} view: expansion of {i!r} is shown before its box is clicked"
                     for i, shown in v["expansions"] if shown]
    _fail(problems, "the page does not draw the netlist")
    return unread


def _expansions(driver) -> int:
    """Open every box, outermost first: a click shows its expansion; on the first box of a
    view a second click hides it and a third shows it again. Returns the number of boxes."""
    n = 0
    for view in VIEWS:
        done: set[str] = set()
        while todo := [i for i in driver.execute_script(_BOXES, view) if i not in done]:
            inst = todo[0]
            for click, shown in enumerate((True, False, True) if not done else (True,)):
                got = driver.execute_script(_CLICK_BOX, view, inst)
                if got is None:
                    raise AssertionError(f"{view} view: cannot click the box of {inst!r}: no "
                                         "point of it reaches it (covered by another?)")
                if got != shown:
                    raise AssertionError(
                        f"{view} view: click {click + 1} on the box of {inst!r} leaves its "
                        f"expansion {'hidden' if shown else 'shown'}")
            done.add(inst)
            n += 1
    return n


def _clicks(driver, exp: Expected, unread: set[str]) -> int:
    """Click keys (all, or an even sample of a large page), rotating the view clicked in;
    returns how many were clicked."""
    keys = sorted(exp.keys)
    if len(keys) > ALL_CLICKS:
        keys = [keys[round(i * (len(keys) - 1) / (SAMPLE - 1))] for i in range(SAMPLE)]
    problems = []
    for i, key in enumerate(keys):
        views = [v for v in VIEWS if not (v == "mechanical" and key in unread)]
        view = views[i % len(views)]
        h = driver.execute_script(_CLICK_KEY, view, key)
        where = f"click on {key!r} in the {view} view"
        if h is None:
            raise AssertionError(f"cannot click g.el[data-el={key}] in view {view}: no point "
                                 "of its box reaches it (hidden, covered by another, or empty)")
        problems += [f"{where}: counterpart {m} not highlighted" for m in h["missing"]]
        problems += [f"{where}: {m} also highlighted" for m in h["extra"]]
        local = key.rsplit(".", 1)[-1]
        if local not in h["reading"].lower():
            problems.append(f"{where}: #reading does not name it: {h['reading']!r}")
        _fail(problems, "highlighting")     # at the first wrong click: the rest would repeat it
    return len(keys)


def _geometry(driver) -> dict[str, int]:
    """No two visible g.el boxes intersect and none leaves its svg; returns shown per view."""
    g = driver.execute_script(_GEOMETRY, EPS)
    problems = []
    for view, v in g.items():
        problems += [f"{view} view: {a!r} and {b!r} overlap by {w:.1f} x {h:.1f} px"
                     for a, b, w, h in v["pairs"]]
        problems += [f"{view} view: {a!r} lies outside its drawing" for a in v["outside"]]
    _fail(problems, "layout")
    return {view: v["shown"] for view, v in g.items()}


def check_page(driver, page: Path, netlist: Path, png: Path | None = None) -> dict:
    """Check ``page`` (the page of ``netlist``) against the contract; raises AssertionError
    naming every problem of the first failing check. Returns counts of what was checked."""
    exp = expected(parse_file(str(netlist)))
    br.load(driver, page)
    _console(driver, "while loading")
    _fail([f"requests {u}" for u in br.network_requests(driver)], "the page uses the network")
    unread = _structure(driver, exp)
    boxes = _expansions(driver)
    shown = _geometry(driver)
    clicked = _clicks(driver, exp, unread)
    _console(driver, "while clicking")
    if png is not None:
        br.screenshot(driver, png)
    return {"keys": len(exp.keys), "unread": len(unread), "boxes": boxes, "clicked": clicked,
            "shown": shown}


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def driver():
    reason = br.unavailable()
    if reason:
        if os.environ.get("ISD_REQUIRE_BROWSER") == "1":
            pytest.fail(f"the browser test is required (ISD_REQUIRE_BROWSER=1): {reason}")
        pytest.skip(f"browser test: {reason}")
    d = br.start()
    yield d
    d.quit()


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory) -> Path:
    env = os.environ.get("ISD_ARTEFACTS")
    folder = Path(env) / "browser" if env else tmp_path_factory.mktemp("browser")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def test_missing_browser_is_named(monkeypatch):
    """Without chromium and chromedriver the reason says what to install, and start()
    raises the package's error instead of a selenium traceback."""
    monkeypatch.setattr(br.shutil, "which", lambda name: None)
    reason = br.unavailable()
    assert "apt-get install chromium" in reason and "apt-get install chromium-driver" in reason
    with pytest.raises(br.BrowserUnavailable, match="cannot start: not installed: chromium"):
        br.start()


CONTRACT_NET = DATA / "browser_contract.net"
CONTRACT_HTML = DATA / "browser_contract.html"


def test_contract_page_passes(driver, artefacts):
    """The hand-made contract page passes every check, and each check saw something."""
    png = artefacts / "browser_contract.png"
    got = check_page(driver, CONTRACT_HTML, CONTRACT_NET, png)
    print(f"screenshot: {png}")
    assert got == {"keys": 10, "unread": 1, "boxes": 6, "clicked": 10,
                   "shown": {"mechanical": 9, "mobility": 10, "force-voltage": 11}}
    assert png.read_bytes().startswith(b"\x89PNG")


def _nth(text: str, old: str, new: str, n: int = 0) -> str:
    """``text`` with the n-th occurrence of ``old`` replaced by ``new``."""
    parts = text.split(old)
    assert len(parts) > n + 1, f"fixture has no occurrence {n} of {old!r}"
    return old.join(parts[:n + 1]) + new + old.join(parts[n + 1:])


_RC1 = '<g class="el" data-el="rc1"><rect x="130" y="10" width="40" height="30"/><text x="150" y="55">Rc1</text></g>'


def _rc1_at(x: int) -> str:
    """Element rc1 (symbol and label) moved to ``x`` [px]."""
    return _RC1.replace('x="130"', f'x="{x}"').replace('x="150"', f'x="{x + 20}"')


_SELECT = """for (const e of document.querySelectorAll('[data-el="' + CSS.escape(key) + '"]'))"""
BROKEN = {   # name: (what is changed, (old, new, occurrence), the failure expected)
    "console-error": (("</body>", "<script>console.error('broken on purpose')</script></body>", 0),
                      "console errors while loading"),
    "exception-on-click": (('READINGS[key];', 'READINGS[key]; null.boom;', 0),
                           "console errors while clicking"),
    "network": (("</body>", '<img src="https://example.com/logo.png"></body>', 0),
                "the page uses the network"),
    "missing-element": ((_RC1, "", 1), "mobility view: element 'rc1' is not drawn"),
    "duplicate-element": ((_RC1, _RC1 + _rc1_at(570), 2),
                          "force-voltage view: element 'rc1' is drawn 2 times"),
    "unread-drawn": (('<g class="inst" data-inst="xc">',
                      _rc1_at(450).replace("rc1", "gx")
                      + '<g class="inst" data-inst="xc">', 0),
                     "mechanical view: 'gx' is drawn .* listed as unread"),
    "outside-expansion": (('<g class="el" data-el="l.xc.lkc">', '</g><g class="el" data-el="l.xc.lkc">', 0),
                          "'l.xc.lkc' is in the expansion of '', not of 'xc'"),
    "flat-mobility": (('<g class="inst" data-inst="xc">', '<g class="instance" data-inst="xc">', 1),
                      "mobility view: no box g.inst\\[data-inst=xc\\]"),
    "expansion-stuck": (('.classList.toggle("open")', '.classList.toggle("shut")', 0),
                        "click 1 on the box of 'xc' leaves its expansion hidden"),
    "partial-highlight": ((_SELECT, _SELECT.replace("'[data-el", "'svg [data-el"), 0),
                          "counterpart tr\\[data-el=.*\\] not highlighted"),
    "stale-highlight": (('for (const e of document.querySelectorAll(".hl")) e.classList.remove("hl");', "", 0),
                        "also highlighted"),
    "no-reading": (("READINGS[key];", '"";', 0), "#reading does not name it"),
    "overlap": ((_RC1, _rc1_at(90), 1),
                "mobility view: 'lk1' and 'rc1' overlap by 20.0 x "),
    "overlap-when-expanded": (('<rect x="10" y="170"', '<rect x="30" y="90"', 1),
                              "mobility view: 'l.xc.lkc' and 'r.xc.xf.rf' overlap"),
    "covered": (("</g></g></svg>", '</g></g><rect x="60" y="0" width="60" height="60" fill="#fff"/></svg>', 1),
                "cannot click g.el\\[data-el=lk1\\] in view mobility"),
    "outside-drawing": ((_RC1, _rc1_at(700), 0),
                        "mechanical view: 'rc1' lies outside its drawing"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_contract_page_fails(driver, tmp_path, name):
    """Each check can fail: a copy of the contract page broken in one way fails that check."""
    (old, new, n), message = BROKEN[name]
    page = tmp_path / f"{name}.html"
    page.write_text(_nth(CONTRACT_HTML.read_text(encoding="utf-8"), old, new, n),
                    encoding="utf-8")
    with pytest.raises(AssertionError, match=message):
        check_page(driver, page, CONTRACT_NET)


@pytest.mark.parametrize("net", NETLISTS, ids=lambda p: p.stem)
def test_bundled_page_in_browser(driver, artefacts, tmp_path, net):
    """The page of every bundled netlist passes the contract in chromium; its PNG is kept."""
    from circuits.analogy.cli import main

    page = tmp_path / f"{net.stem}.html"
    assert main([str(net), "--html", str(page)]) == 0
    png = artefacts / f"{net.stem}.png"
    got = check_page(driver, page, net, png)
    print(f"{net.name}: {got}; screenshot: {png}")
    assert got["clicked"] >= min(5, got["keys"]) and png.stat().st_size > 0
