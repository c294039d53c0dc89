#!/usr/bin/env python3
"""Open a nadir report.html in headless Chromium and fail on a console error,
a script error or an image that does not load; save a screenshot.

    python3 .ci/browser_check.py OUT_DIR/report.html SCREENSHOT.png

Standard library only. Chromium is Debian's (`apt-get install chromium`),
started headless with a fresh profile and no background networking (the
machine has no internet). The check copies the report, appends a script
that runs at `load`, inspects every <img> (complete, natural size > 0) and
writes its verdict into the DOM, which `--dump-dom` prints; console
messages come from Chromium's own log on stderr.
"""
import json
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

# Runs first: records console errors and uncaught script errors.
HOOK = """<script>
window.__nadirErrors = [];
const __origError = console.error;
console.error = (...a) => { window.__nadirErrors.push('console.error: ' + a.join(' ')); __origError(...a); };
window.addEventListener('error', e => window.__nadirErrors.push('script error: ' + (e.message || e.target && e.target.src)), true);
</script>"""

# Runs at load: checks every image and writes the verdict into the DOM.
CHECK = """
<script>
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const bad = imgs.filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt || i.src.slice(0, 40));
  bad.forEach(b => console.error('image did not load: ' + b));
  const d = document.createElement('div');
  d.id = 'nadir-check';
  d.textContent = JSON.stringify({images: imgs.length, bad: bad, errors: window.__nadirErrors});
  document.body.appendChild(d);
});
</script>
"""

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    sys.exit("browser_check: no chromium on PATH (apt-get install chromium)")


def run(browser, profile, args):
    return subprocess.run(
        [browser, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    report = pathlib.Path(sys.argv[1]).resolve()
    shot = pathlib.Path(sys.argv[2]).resolve()
    browser = chromium()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        html = report.read_text(encoding="utf-8")
        check = tmp / "check.html"
        if "<head>" not in html or "</body>" not in html:
            sys.exit("browser_check: not an HTML page with <head> and </body>")
        page = html.replace("<head>", "<head>" + HOOK, 1).replace("</body>", CHECK + "</body>")
        check.write_text(page, encoding="utf-8")
        r = run(
            browser,
            tmp / "p1",
            ["--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", "--dump-dom", check.as_uri()],
        )
        m = re.search(r'<div id="nadir-check">(.*?)</div>', r.stdout)
        if not m:
            sys.exit(f"browser_check: the check did not run (exit {r.returncode}):\n{r.stderr[-2000:]}")
        verdict = m.group(1).replace("&quot;", '"')
        console = [l for l in r.stderr.splitlines() if "CONSOLE" in l and ("error" in l.lower())]
        s = run(browser, tmp / "p2", ["--window-size=1280,6000", f"--screenshot={shot}", report.as_uri()])
        ok_shot = shot.is_file() and shot.stat().st_size > 10_000
        print(f"browser_check: {report.name}: {verdict}; screenshot {shot} ({shot.stat().st_size if shot.is_file() else 0} bytes)")
        for l in console:
            print("  console:", l)
        v = json.loads(verdict)
        failed = v["bad"] or v["errors"] or console or v["images"] == 0 or not ok_shot
        if failed:
            if not ok_shot:
                print(f"  screenshot missing or empty (exit {s.returncode}): {s.stderr[-1000:]}")
            sys.exit("browser_check: FAILED")
        print("browser_check: ok")


if __name__ == "__main__":
    main()
