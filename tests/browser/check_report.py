"""Open an imurig HTML report in headless Chromium and fail on any console error.

Usage: check_report.py REPORT_DIR

Checks, each of which can fail:
- report.html loads with no console error or warning, no page error, no failed request;
- the page has a table of contents whose every link points at an element that exists;
- every plot file under REPORT_DIR/plots (PNG and SVG) loads as an image with a non-zero size;
- a screenshot of the report is written to REPORT_DIR/report_screenshot.png for a person to look at.
Prints 'N passed, M failed' and exits non-zero when anything failed.
"""

import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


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
        page = browser.new_page(viewport={"width": 1280, "height": 900})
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
        for plot in plots:
            problems.clear()
            img = browser.new_page()
            img.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
            img.set_content(f'<img id="p" src="{plot.as_uri()}">')
            img.wait_for_load_state("load")
            w = img.evaluate(
                "() => new Promise(r => { const i = document.getElementById('p');"
                " if (i.complete) r(i.naturalWidth);"
                " else { i.onload = () => r(i.naturalWidth); i.onerror = () => r(0); } })"
            )
            check(w > 0 and not problems, f"{plot.name} is a valid image (width {w}, {problems})")
            img.close()
        browser.close()

    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
