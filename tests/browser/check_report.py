"""Open an imurig HTML report in headless Chromium and fail on any console error.

Usage: check_report.py REPORT_DIR

Checks, each of which can fail:
- report.html loads with no console error or warning, no page error, no failed request;
- the page has a table of contents whose every link points at an element that exists;
- the pooled calibration table (the table after `#table-calibration`) starts on the first
  screen (its top above the 900 px viewport height), it and its verdict column are within
  the 1280 px viewport's width, and the verdict line is above it;
- the page is at most MAX_SCREENS screens of 900 px tall (the report folds its details);
- every plot file under REPORT_DIR/plots (PNG and SVG) loads as an image with a non-zero size;
- a screenshot of the report is written to REPORT_DIR/report_screenshot.png for a person to look at.
Prints 'N passed, M failed' and exits non-zero when anything failed.
"""

import struct
import sys
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1280, "height": 900}
# The demo report is about eight screens; twelve leaves room without letting it grow back.
MAX_SCREENS = 12
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def png_problem(path: Path) -> str | None:
    """Strict PNG check: signature, every chunk's CRC, IHDR first, IEND last, IDAT inflates."""
    data = path.read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "bad signature"
    pos, names, idat = 8, [], b""
    while pos + 12 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        name = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if len(body) != length or pos + 12 + length > len(data):
            return f"chunk {name!r} truncated"
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        if zlib.crc32(name + body) != crc:
            return f"chunk {name!r} CRC mismatch"
        names.append(name)
        if name == b"IDAT":
            idat += body
        pos += 12 + length
    if not names or names[0] != b"IHDR" or names[-1] != b"IEND":
        return f"chunks {names[:3]}...{names[-1:]} (want IHDR first, IEND last)"
    try:
        zlib.decompress(idat)
    except zlib.error as e:
        return f"image data does not inflate: {e}"
    return None


def svg_problem(path: Path) -> str | None:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        return f"not XML: {e}"
    return None if root.tag.endswith("svg") else f"root element {root.tag}"


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    report_dir = Path(sys.argv[1]).resolve()
    html = report_dir / "report.html"
    if not html.is_file():
        print(f"no report.html in {report_dir}", file=sys.stderr)
        return 2
    passed, failed = 0, 0

    def check(ok: bool, what: str) -> None:
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print(f"FAIL: {what}", file=sys.stderr)

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport=VIEWPORT)
        problems = []
        page.on(
            "console",
            lambda m: problems.append(f"console {m.type}: {m.text}")
            if m.type in ("error", "warning")
            else None,
        )
        page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
        page.goto(html.as_uri())
        page.wait_for_load_state("load")
        check(not problems, f"report.html loads cleanly: {problems}")

        links = page.eval_on_selector_all(
            "a[href^='#']", "els => els.map(e => e.getAttribute('href').slice(1))"
        )
        check(len(links) > 0, "report.html has a table of contents")
        missing = [
            t for t in links if not page.evaluate("id => !!document.getElementById(id)", t)
        ]
        check(not missing, f"every contents link has its target: missing {missing}")

        table_top = page.evaluate(
            "() => { const h = document.getElementById('table-calibration');"
            " const w = h && h.nextElementSibling;"
            " const t = w && (w.tagName === 'TABLE' ? w : w.querySelector('table'));"
            " return t ? t.getBoundingClientRect().top : null; }"
        )
        check(
            table_top is not None and table_top < VIEWPORT["height"],
            f"the pooled calibration table starts on the first screen (top {table_top} px)",
        )
        verdict_right = page.evaluate(
            "() => { const h = document.getElementById('table-calibration');"
            " const t = h && h.nextElementSibling && h.nextElementSibling.querySelector('table');"
            " const i = t ? [...t.querySelectorAll('th')].findIndex(c => c.textContent === 'verdict') : -1;"
            " return i < 0 ? null : t.querySelectorAll('th')[i].getBoundingClientRect().right; }"
        )
        check(
            verdict_right is not None and verdict_right <= VIEWPORT["width"],
            f"the pooled table's verdict column is on screen (right edge {verdict_right} px)",
        )
        table_right = page.evaluate(
            "() => { const h = document.getElementById('table-calibration');"
            " const t = h && h.nextElementSibling && h.nextElementSibling.querySelector('table');"
            " return t ? t.getBoundingClientRect().right : null; }"
        )
        check(
            table_right is not None and table_right <= VIEWPORT["width"],
            f"the whole pooled table fits the viewport's width (right edge {table_right} px)",
        )
        verdict_box = page.evaluate(
            "() => { const v = document.querySelector('#summary .verdict');"
            " return v ? v.getBoundingClientRect().bottom : null; }"
        )
        check(
            verdict_box is not None and table_top is not None and verdict_box < table_top,
            f"the verdict line is above the table (bottom {verdict_box} px)",
        )
        height = page.evaluate("() => document.documentElement.scrollHeight")
        limit = MAX_SCREENS * VIEWPORT["height"]
        print(f"page height {height} px ({height / VIEWPORT['height']:.1f} screens of 900 px)")
        check(height <= limit, f"page height {height} px <= {limit} px")

        inline_svgs = page.eval_on_selector_all("svg", "els => els.length")
        inline_imgs = page.eval_on_selector_all(
            "img", "els => els.filter(i => i.complete && i.naturalWidth > 0).length"
        )
        check(inline_svgs + inline_imgs > 0, "report.html embeds its plots")
        page.screenshot(path=str(report_dir / "report_screenshot.png"), full_page=False)

        plots = sorted((report_dir / "plots").glob("*.png")) + sorted(
            (report_dir / "plots").glob("*.svg")
        )
        check(len(plots) > 0, "plots directory has plot files")
        # Load every plot file as an <img> from a file:// page next to them (a blank page
        # may not load local files), and wait for each to decode.
        probe = report_dir / ".image_check.html"
        probe.write_text(
            "<html><body>"
            + "".join(f'<img src="plots/{q.name}">' for q in plots)
            + "</body></html>"
        )
        try:
            problems.clear()
            img = browser.new_page()
            img.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
            img.goto(probe.as_uri())
            img.wait_for_load_state("load")
            widths = img.evaluate(
                "() => Promise.all([...document.images].map(i => i.decode()"
                ".then(() => i.naturalWidth, () => 0)))"
            )
            img.close()
        finally:
            probe.unlink()
        check(not problems, f"plot files load without console errors: {problems}")
        for plot, w in zip(plots, widths):
            check(w > 0, f"{plot.name} decodes in Chromium (width {w})")
            problem = png_problem(plot) if plot.suffix == ".png" else svg_problem(plot)
            check(problem is None, f"{plot.name} is a well-formed file: {problem}")
        browser.close()

    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
