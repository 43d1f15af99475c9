"""A report opened in headless Chromium (Debian's `chromium`): what a person would see at 100 % zoom.

    python -m verify.browser reports/paper/index.html [--screenshot FILE] [--width 1400]

No driver is needed: a copy of the page gets a small script in its <head> that records, once the page
has loaded, every image's natural and shown width and its smallest font (the report's
data-min-font-px), every link of the table of contents and whether its target exists, and every error
the page raised or logged (window errors, failed resources, console.error); Chromium's --dump-dom
returns the page with that record in a <pre>. A second run takes the screenshot at the page's full
height. `check` names each problem: an image that did not decode, text drawn smaller than
MIN_TEXT_PX on the screen, a dead contents link, an error.
"""
from __future__ import annotations

import argparse
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

MIN_TEXT_PX = 10.0           # the smallest legible text on the screen at 100 % zoom (CSS px)
MAX_SHOT_HEIGHT = 16000      # px: Chromium's screenshot of a taller page is cut here
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=15000"]

PROBE = """<script>
window.__probe_errors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  window.__probe_errors.push(t && t.tagName
    ? 'failed to load ' + t.tagName + ' ' + (t.currentSrc || t.src || '').slice(0, 60)
    : 'error: ' + e.message);
}, true);
(function () { var ce = console.error; console.error = function () {
  window.__probe_errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
  ce.apply(console, arguments); }; })();
window.addEventListener('load', function () {
  var images = Array.prototype.map.call(document.images, function (i) {
    var f = i.closest('figure');
    return {id: f ? f.id : '', natural: i.naturalWidth, shown: i.getBoundingClientRect().width, complete: i.complete,
            font: parseFloat(i.getAttribute('data-min-font-px') || '0'),
            caption: f && f.querySelector('figcaption') ? f.querySelector('figcaption').textContent : ''};
  });
  var links = Array.prototype.map.call(document.querySelectorAll('nav#contents a'), function (a) {
    var id = a.getAttribute('href').slice(1);
    return {href: id, text: a.textContent, target: !!document.getElementById(id)};
  });
  var pre = document.createElement('pre'); pre.id = 'browser-probe';
  pre.textContent = JSON.stringify({images: images, links: links, errors: window.__probe_errors,
                                    width: document.documentElement.clientWidth,
                                    height: document.documentElement.scrollHeight});
  document.body.appendChild(pre);
});
</script>"""


def chromium() -> str | None:
    """The Chromium executable, or None when it is not installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(exe: str, args: list[str], profile: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, HOME=str(profile)))


def probe(page: Path, width: int = 1400, screenshot: Path | None = None) -> dict:
    """The probe's record of `page` in a window `width` px wide; with a screenshot of the whole page."""
    exe = chromium()
    if exe is None:
        raise RuntimeError("chromium is not installed (Debian: apt-get install chromium; .ci/setup installs it)")
    page = Path(page).resolve()
    text = page.read_text()
    if "<head>" not in text:
        raise RuntimeError(f"{page}: no <head> to put the probe in")
    with tempfile.TemporaryDirectory() as tmp:
        copy = page.parent / f".probe-{os.getpid()}-{page.name}"      # beside it: relative links still work
        copy.write_text(text.replace("<head>", "<head>" + PROBE, 1))
        try:
            run = _run(exe, [f"--window-size={width},900", "--enable-logging=stderr", "--v=0", "--dump-dom",
                             copy.as_uri()], Path(tmp) / "profile1")
        finally:
            copy.unlink()
        match = re.search(r'<pre id="browser-probe">(.*?)</pre>', run.stdout, re.S)
        if not match:
            raise RuntimeError(f"chromium did not run the probe (exit {run.returncode}): "
                               + " | ".join(run.stderr.strip().splitlines()[-3:]))
        record = json.loads(html.unescape(match.group(1)))
        record["console"] = [ln for ln in run.stderr.splitlines() if ":CONSOLE(" in ln]
        if screenshot:
            height = min(MAX_SHOT_HEIGHT, max(900, int(record["height"])))
            shot = _run(exe, [f"--window-size={width},{height}", f"--screenshot={Path(screenshot).resolve()}",
                              page.as_uri()], Path(tmp) / "profile2")
            if not Path(screenshot).is_file():
                raise RuntimeError(f"chromium wrote no screenshot (exit {shot.returncode})")
            record["screenshot"] = str(screenshot)
            record["screenshot_height"] = height
    return record


def check(record: dict, min_text_px: float = MIN_TEXT_PX) -> list[str]:
    """Every problem the probe saw, one line each (empty: the page is fine)."""
    problems = [f"image {i['id'] or '?'} did not decode (naturalWidth 0)"
                for i in record["images"] if not i["natural"] or not i["complete"]]
    for i in record["images"]:
        if i["natural"] and i["font"]:
            px = i["font"] * i["shown"] / i["natural"]
            if px < min_text_px:
                problems.append(f"image {i['id']}: its smallest text is {px:.1f} px on the screen "
                                f"(below {min_text_px:g} px)")
    problems += [f"contents link #{ln['href']} ({ln['text']}) has no target" for ln in record["links"]
                 if not ln["target"]]
    problems += [f"the page: {e}" for e in record["errors"]]
    problems += [f"console: {ln}" for ln in record.get("console", []) if "error" in ln.lower()]
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m verify.browser", description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path, help="the report's index.html")
    parser.add_argument("--width", type=int, default=1400, help="window width, px (default 1400)")
    parser.add_argument("--screenshot", type=Path, help="write a PNG of the whole page here")
    args = parser.parse_args(argv)
    if not args.page.is_file():
        print(f"error: no such page: {args.page}", file=sys.stderr)
        return 2
    try:
        record = probe(args.page, args.width, args.screenshot)
    except (RuntimeError, subprocess.TimeoutExpired) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    problems = check(record)
    print(f"{len(record['images'])} images, {len(record['links'])} contents links, page {record['width']} x "
          f"{record['height']} px" + (f"; screenshot {record['screenshot']}" if args.screenshot else ""))
    for p in problems:
        print(f"  {p}")
    print("browser: no problems" if not problems else f"browser: {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
