"""Open every calibration certificate in headless Chromium, check it, and print it to PDF.

Usage: check_certificates.py CERT_DIR

Checks, each of which can fail, per CERT_DIR/*.html:
- it loads with no console error or warning, no page error, no failed request;
- its title and heading name the sensor, and it has the Results, Verification and
  Traceability sections;
- every SHA-256 in the traceability table is 64 hex digits;
- Chromium prints it to an A4 PDF (CERT_DIR/<sensor>.pdf) that starts with `%PDF-` and is
  1 to 3 pages long.
Prints 'N passed, M failed' and exits non-zero when anything failed.
"""

import re
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"


def main() -> int:
    cert_dir = Path(sys.argv[1])
    certs = sorted(cert_dir.glob("*.html"))
    passed = failed = 0

    def check(ok: bool, what: str) -> None:
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print(f"FAIL {what}")

    check(bool(certs), f"certificates in {cert_dir}")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        for cert in certs:
            sensor = cert.stem
            page = browser.new_page()
            problems = []
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
                    if m.type in ("error", "warning") else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
            page.goto(cert.resolve().as_uri())
            page.wait_for_load_state("load")
            check(not problems, f"{cert.name} loads cleanly: {problems}")
            check(sensor in page.title(), f"{cert.name}: title names {sensor}")
            h1 = page.locator("h1").inner_text()
            check(sensor in h1, f"{cert.name}: heading names {sensor} ({h1!r})")
            sections = [h.inner_text() for h in page.locator("h2").all()]
            for want in ("Results", "Verification", "Traceability"):
                check(want in sections, f"{cert.name}: section {want} ({sections})")
            hashes = [c.inner_text() for c in page.locator("td.mono").all()]
            check(bool(hashes) and all(re.fullmatch(r"[0-9a-f]{64}", h) for h in hashes),
                  f"{cert.name}: SHA-256 values ({hashes[:2]}...)")
            pdf = cert.with_suffix(".pdf")
            page.pdf(path=str(pdf), format="A4", print_background=True)
            data = pdf.read_bytes()
            pages = len(re.findall(rb"/Type\s*/Page[^s]", data))
            check(data.startswith(b"%PDF-") and 1 <= pages <= 3,
                  f"{cert.name}: printed to PDF ({len(data)} bytes, {pages} page(s))")
            page.close()
        browser.close()
    print(f"certificates: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
