"""The quick campaign's report opened in headless Chromium at 1400 px (verify/browser.py): every image
decodes, every figure's text is legible at 100 % zoom, the contents links land, the page logs no
error; a screenshot of the whole page is kept for a person to look at (its path is printed).

Skipped only when Chromium is not installed (.ci/setup installs Debian's chromium, so CI runs it).
"""
import base64
import shutil

import pytest

from tests.quick_report import for_humans
from verify import browser

pytestmark = [pytest.mark.solid,
              pytest.mark.skipif(browser.chromium() is None,
                                 reason="chromium is not installed (apt-get install chromium; .ci/setup does)")]


@pytest.fixture(scope="module")
def report(quick_report):
    return quick_report


def test_the_report_in_a_1400_px_browser_window(report, tmp_path):
    campaign, results, out = report
    shot = tmp_path / "report-1400.png"
    record = browser.probe(out / "index.html", width=1400, screenshot=shot)
    kept = for_humans("report-1400.png")
    shutil.copyfile(shot, kept)
    print(f"\nscreenshot of the report at 1400 px: {kept}")
    html = (out / "index.html").read_text()
    assert len(record["images"]) == html.count("<img ") >= 8            # every figure and the animation
    assert browser.check(record) == []
    assert record["width"] == 1400
    # every matplotlib figure and the animation carry their smallest font, so the legibility check saw them
    names = {i["id"] for i in record["images"] if i["font"]}
    assert {"fig-luffing-animation-gif", "fig-dynamic-paper-m0-png", "fig-dynamic-paper-m0-stages-png",
            "fig-deflection-m0-png", "fig-error-vs-nodes-png"} <= names
    assert all(i["shown"] >= 0.9 * i["natural"] for i in record["images"] if i["font"])   # not shrunk
    assert (out / "luffing_animation.gif").stat().st_size < 4e6              # a few MB at most
    # the contents reach every section
    assert {"Acceptance at N = 28", "Dynamics: the luffing motion", "ParaView files", "Provenance"} <= {
        ln["text"] for ln in record["links"]}
    # the captions name the paper's figures they reproduce (the paper's boom, 0 kg dynamics in quick)
    captions = " ".join(i["caption"] for i in record["images"])
    for fig in ("Fig. 4)", "Fig. 5)", "Fig. 6)", "Figs. 7-10)"):
        assert fig in captions, fig
    # the screenshot is the page as drawn, not an empty window
    from PIL import Image
    with Image.open(shot) as im:
        assert im.width == 1400 and im.height == record["screenshot_height"] > 3000
        assert len(im.convert("RGB").resize((350, 700)).getcolors(1 << 20)) > 200


def test_the_check_fails_on_a_broken_image_and_a_logged_error(tmp_path):
    good = base64.b64encode(_tiny_png()).decode()
    page = tmp_path / "broken.html"
    page.write_text("<!doctype html><html><head><meta charset='utf-8'></head><body>"
                    "<nav id='contents'><a href='#nowhere'>dead link</a></nav>"
                    f"<figure id='good'><img src='data:image/png;base64,{good}' data-min-font-px='12'></figure>"
                    "<figure id='broken'><img src='data:image/png;base64,iVBORw0KGgoAAAA='></figure>"
                    f"<figure id='shrunk'><img src='data:image/png;base64,{good}' width='2' "
                    "data-min-font-px='12'></figure>"
                    "<script>console.error('something went wrong')</script></body></html>")
    record = browser.probe(page, width=1400)
    # what the probe measured in the page: the 40 px wide PNG decoded at its natural width, drawn 2 px
    # wide where the page says so; the truncated one did not decode
    images = {i["id"]: i for i in record["images"]}
    assert (images["good"]["natural"], images["good"]["shown"], images["good"]["complete"]) == (40, 40, True)
    assert (images["shrunk"]["natural"], images["shrunk"]["shown"]) == (40, 2)
    assert images["broken"]["natural"] == 0
    assert record["links"] == [{"href": "nowhere", "text": "dead link", "target": False}]
    problems = browser.check(record)
    text = "\n".join(problems)
    assert "image broken did not decode" in text
    # 12 px text drawn at 2 / 40 of its size: 0.6 px on the screen (browser.check's font * shown / natural)
    assert "image shrunk: its smallest text is 0.6 px" in text and "image good" not in text
    assert "contents link #nowhere" in text and "console.error: something went wrong" in text


def _tiny_png():
    import io
    from PIL import Image
    buf = io.BytesIO()
    Image.new("RGB", (40, 20), (200, 30, 30)).save(buf, format="PNG")
    return buf.getvalue()
