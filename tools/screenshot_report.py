"""Renders a `gantry-tau reproduce` report.html in a headless Chromium and saves a screenshot.

Usage (from the repository root; see tools/README.md):

    python3 tools/screenshot_report.py gantry-tau-report/report.html -o report.png

With Playwright (`pip install playwright`; its own browser download is not needed) the whole page
is captured and every request the page makes is blocked and reported: a self-contained report
makes none, so the script exits 1 if it tried to load anything. Without Playwright it falls back
to Chromium's own `--screenshot` (one window of --width x --height pixels, no request check).
The browser is --browser, or the first of chromium, chromium-browser, google-chrome on PATH.
"""
import argparse
import pathlib
import shutil
import subprocess
import sys
import tempfile

# Flags for a machine without network access: no background connections, no first-run UI.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
]


def find_browser(explicit):
    if explicit:
        return explicit
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("no Chromium found: install it (Debian: apt-get install chromium) or pass --browser")


def with_playwright(browser, url, out, width, height):
    """Full-page screenshot; returns the requests the page tried to make (all blocked)."""
    from playwright.sync_api import sync_playwright

    requests = []

    def block(route):
        if route.request.url != url:
            requests.append(route.request.url)
            route.abort()
        else:
            route.continue_()

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=browser, args=CHROMIUM_FLAGS[1:])
        page = b.new_page(viewport={"width": width, "height": height})
        page.route("**/*", block)
        page.goto(url, wait_until="load")
        page.screenshot(path=str(out), full_page=True)
        b.close()
    return requests


def with_chromium_cli(browser, url, out, width, height):
    """One window of width x height pixels by Chromium's own --screenshot."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
             f"--screenshot={out}", f"--window-size={width},{height}",
             "--hide-scrollbars", url],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=pathlib.Path, help="the report.html to render")
    ap.add_argument("-o", "--out", type=pathlib.Path, default=pathlib.Path("report.png"),
                    help="screenshot file (PNG; default report.png)")
    ap.add_argument("--width", type=int, default=1200, help="viewport width, px (default 1200)")
    ap.add_argument("--height", type=int, default=900,
                    help="viewport height, px (default 900; the CLI fallback captures only this)")
    ap.add_argument("--browser", help="Chromium executable (default: found on PATH)")
    args = ap.parse_args()

    if not args.report.is_file():
        sys.exit(f"{args.report}: no such file")
    url = args.report.resolve().as_uri()
    out = args.out.resolve()
    browser = find_browser(args.browser)
    try:
        import playwright  # noqa: F401
    except ImportError:
        print("playwright not installed: one window by chromium --screenshot", file=sys.stderr)
        with_chromium_cli(browser, url, out, args.width, args.height)
        print(f"wrote {out}")
        return 0
    requests = with_playwright(browser, url, out, args.width, args.height)
    print(f"wrote {out}")
    if requests:
        print(f"the page tried to load {len(requests)} resource(s), all blocked:", file=sys.stderr)
        for r in requests:
            print(f"  {r}", file=sys.stderr)
        return 1
    print("the page loaded nothing besides itself")
    return 0


if __name__ == "__main__":
    sys.exit(main())
