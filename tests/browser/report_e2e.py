#!/usr/bin/env python3
"""End-to-end test of `stylefill report` in headless Chromium, driven over WebDriver.

Builds a corpus (the procedural demo by default, or --bvh-dir), fills it, writes the
report, opens it in Chromium and checks: no console errors, one grid cell per
action x style with the statuses `coverage --json` implies, clicking a generated cell
shows it next to its neutral input and a style example, the canvases change while
playing and freeze when paused, and the page decodes positions exactly as the
documented format says (checked against an independent decoder here).

Exit 77 (ctest: skipped) when Chromium or ChromeDriver is absent, unless
STYLEFILL_REQUIRE_BROWSER=1, which makes that a failure. Only the standard library.
"""
import argparse
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
import zlib

SKIP = 77


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail("%s exited %d\n%s%s" % (" ".join(cmd), r.returncode, r.stdout, r.stderr))
    return r.stdout


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class WebDriver:
    """The few W3C WebDriver endpoints the test needs, over plain HTTP."""

    def __init__(self, driver, browser, profile):
        self.port = free_port()
        self.log = open(os.path.join(profile, "chromedriver.log"), "w")
        self.proc = subprocess.Popen([driver, "--port=%d" % self.port], stdout=self.log, stderr=subprocess.STDOUT)
        self.base = "http://127.0.0.1:%d" % self.port
        for _ in range(200):
            try:
                if self.call("GET", "/status")["value"].get("ready"):
                    break
            except (urllib.error.URLError, ConnectionError):
                pass
            time.sleep(0.05)
        else:
            fail("chromedriver did not become ready on port %d" % self.port)
        caps = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:loggingPrefs": {"browser": "ALL"},
            "goog:chromeOptions": {"binary": browser, "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--user-data-dir=" + os.path.join(profile, "chrome-profile"), "--window-size=1240,1480",
                "--hide-scrollbars", "--force-device-scale-factor=1"]}}}}
        self.session = self.call("POST", "/session", caps)["value"]["sessionId"]

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=60) as r:
                return json.loads(r.read())
        except urllib.error.HTTPError as e:
            fail("WebDriver %s %s: %s" % (method, path, e.read().decode(errors="replace")[:2000]))

    def s(self, method, path, body=None):
        return self.call(method, "/session/%s%s" % (self.session, path), body)["value"]

    def js(self, script, *args):
        return self.s("POST", "/execute/sync", {"script": script, "args": list(args)})

    def js_async(self, script, *args):
        return self.s("POST", "/execute/async", {"script": script, "args": list(args)})

    def find(self, css):
        found = self.s("POST", "/elements", {"using": "css selector", "value": css})
        return [list(e.values())[0] for e in found]

    def wait_for(self, script, what, seconds=30):
        end = time.time() + seconds
        while time.time() < end:
            if self.js(script):
                return
            time.sleep(0.05)
        fail("timed out waiting for " + what)

    def screenshot(self, element=None):
        path = "/element/%s/screenshot" % element if element else "/screenshot"
        return base64.b64decode(self.s("GET", path))

    def browser_log(self):
        # ChromeDriver's log endpoint (not part of W3C WebDriver, but stable for years).
        return self.call("POST", "/session/%s/se/log" % self.session, {"type": "browser"})["value"]

    def close(self):
        try:
            self.call("DELETE", "/session/" + self.session)
        finally:
            self.proc.terminate()
            self.proc.wait(timeout=10)
            self.log.close()


def embedded_data(html_path):
    html = open(html_path, encoding="utf-8").read()
    start_tag = '<script id="report-data" type="application/json">'
    a = html.index(start_tag) + len(start_tag)
    b = html.index("</script>", a)
    return json.loads(html[a:b])


def decode_positions(p):
    """The documented format, decoded independently of the page and of the C++ code."""
    raw = zlib.decompress(base64.b64decode(p["data"]))
    n = p["frames"] * p["joints"] * 3
    if len(raw) != 2 * n:
        fail("positions inflate to %d bytes, expected %d" % (len(raw), 2 * n))
    deltas = struct.unpack("<%dH" % n, raw)
    level = [0] * (p["joints"] * 3)
    out = []
    for i, d in enumerate(deltas):
        slot = i % (p["joints"] * 3)
        level[slot] = (level[slot] + d) & 0xFFFF
        out.append(p["origin"][i % 3] + p["step"] * level[slot])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stylefill", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--bvh-dir", help="import these BVH files instead of the procedural corpus")
    ap.add_argument("--name-template", default="dataset-1_{action}_{style}_{take}.bvh")
    ap.add_argument("--neutral", default="normal")
    ap.add_argument("--cell", help="ACTION:STYLE to click (default: the first generated cell)")
    ap.add_argument("--screenshot", help="write a PNG of the page after clicking the cell here")
    args = ap.parse_args()

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    if not browser or not driver:
        msg = "Chromium or ChromeDriver not found (Debian packages chromium, chromium-driver)"
        if os.environ.get("STYLEFILL_REQUIRE_BROWSER") == "1":
            fail(msg + " but STYLEFILL_REQUIRE_BROWSER=1")
        print("[skipped] " + msg)
        return SKIP

    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    sf = args.stylefill
    db = os.path.join(args.workdir, "corpus.db")
    if args.bvh_dir:
        run([sf, "import", db, args.bvh_dir, "--name-template", args.name_template, "--neutral", args.neutral])
    else:
        bvh = os.path.join(args.workdir, "bvh")
        run([sf, "synth", bvh])
        run([sf, "import", db, bvh, "--name-template", "{action}_{style}_{take}.bvh"])
    evaluation = os.path.join(args.workdir, "eval")
    if not args.bvh_dir:  # seconds on the demo corpus; minutes on Bandai
        run([sf, "eval", db, "--report", evaluation, "--methods", "identity,core"])
    run([sf, "enhance", db, "--quiet"])
    report = os.path.join(args.workdir, "report.html")
    run([sf, "report", db, "-o", report] + ([] if args.bvh_dir else ["--eval", evaluation]))
    cov = json.loads(run([sf, "coverage", db, "--json"]))
    data = embedded_data(report)

    profile = tempfile.mkdtemp(prefix="stylefill-chrome-", dir=args.workdir)
    wd = WebDriver(driver, browser, profile)
    try:
        wd.s("POST", "/url", {"url": "file://" + os.path.abspath(report)})
        wd.wait_for("return !!(window.stylefillReport && window.stylefillReport.ready)", "the report script")

        # The evaluation section: one summary row per method, the plot decoded as an image.
        if not args.bvh_dir:
            wd.wait_for("const i = document.querySelector('#eval-body img'); return i && i.complete", "the plot")
            ev = wd.js("""return {rows: document.querySelectorAll('#eval-summary tr').length - 1,
                hidden: document.getElementById('evaluation').hidden,
                width: document.querySelector('#eval-body img').naturalWidth}""")
            if ev["hidden"] or ev["rows"] != len(data["eval"]["summary"]) or ev["width"] <= 0:
                fail("evaluation section: %s, %d summary rows embedded" % (ev, len(data["eval"]["summary"])))

        # Evaluation marks in the grid: one per evaluated cell of the strictest protocol,
        # hit when at least half of its clips were recognized.
        if not args.bvh_dir:
            marks = wd.js("""const n = {};
                document.querySelectorAll('td.cell[data-eval]').forEach(td => n[td.dataset.action + ':' + td.dataset.style] = td.dataset.eval);
                return n;""")
            prot = next(p for p in ("family", "action", "cell") if any(c["protocol"] == p for c in data["eval"]["cells"]))
            want = {c["action"] + ":" + c["style"]: ("hit" if c["synth"] and 2 * c["synth_hit"] >= c["synth"] else "miss")
                    for c in data["eval"]["cells"] if c["protocol"] == prot}
            if not want or marks != want:
                fail("grid eval marks %s, eval.json says %s" % (marks, want))

        # The grid: one cell per action x style, statuses as coverage implies.
        cells = wd.find("td.cell")
        want = len(cov["actions"]) * len(cov["styles"])
        if len(cells) != want:
            fail("grid has %d cells, expected %d" % (len(cells), want))
        by_status = wd.js("""const n = {};
            document.querySelectorAll('td.cell').forEach(td => n[td.dataset.status] = (n[td.dataset.status] || 0) + 1);
            return n;""")
        gen = sum(1 for c in cov["cells"] if c["captured"] == 0 and c["generated"] > 0)
        cap = sum(1 for c in cov["cells"] if c["captured"] > 0)
        if by_status.get("generated", 0) != gen or by_status.get("captured", 0) != cap:
            fail("grid statuses %s, coverage says %d captured and %d generated" % (by_status, cap, gen))
        if gen == 0:
            fail("the corpus has no generated cell to click")

        # Click a generated cell: its clip plays next to the input and a style example.
        if args.cell:
            a, s = args.cell.split(":")
            target = wd.find('td.cell[data-action="%s"][data-style="%s"]' % (a, s))
        else:
            target = wd.find('td.cell[data-status="generated"]')
        if not target:
            fail("no cell to click")
        wd.s("POST", "/element/%s/click" % target[0], {})
        wd.wait_for("return document.getElementById('views').dataset.ready === '1'", "the clip viewer")
        roles = wd.js("return [...document.querySelectorAll('#views figcaption')].map(c => c.textContent)")
        if len(roles) != 3 or not roles[0].startswith("generated") or not roles[1].startswith("neutral input") \
                or not roles[2].startswith("real "):
            fail("viewer shows %s, expected the generated clip, its neutral input and a real example" % roles)
        # Element screenshots crop to the viewport: bring the whole viewer into it.
        wd.js("document.getElementById('viewer').scrollIntoView({block: 'center'})")
        canvas = wd.find("#views canvas")[0]
        first = wd.screenshot(canvas)
        time.sleep(0.6)
        second = wd.screenshot(canvas)
        if first == second:
            fail("the canvas did not change between two screenshots 0.6 s apart while playing")
        wd.s("POST", "/element/%s/click" % wd.find("#play")[0], {})
        time.sleep(0.1)
        paused = [wd.screenshot(canvas)]
        time.sleep(0.4)
        paused.append(wd.screenshot(canvas))
        if paused[0] != paused[1]:
            fail("the canvas kept changing after Pause")
        provenance = wd.js("return document.getElementById('provenance').textContent")
        if "Clips the style was learned from" not in provenance:
            fail("the provenance panel does not list the source clips")

        # The page's decoder against the independent one, on the shown clip.
        clip_id = wd.js("return document.querySelector('#views canvas').dataset.clip")
        clip = data["clips"][clip_id]
        page = wd.js_async("""const done = arguments[arguments.length - 1];
            const r = window.stylefillReport;
            r.decodePositions(r.data.clips[arguments[0]].positions)
              .then(p => done(Array.from(p)), e => done('error: ' + e));""", clip_id)
        if isinstance(page, str):
            fail("page decoder: " + page)
        mine = decode_positions(clip["positions"])
        tol = clip["positions"]["step"] * 0.01 + 1e-4 * abs(max(mine, key=abs))  # float32 rounding
        worst = max(abs(x - y) for x, y in zip(page, mine)) if mine else 0.0
        if len(page) != len(mine) or worst > tol:
            fail("page decodes %d values, worst difference %g (tolerance %g)" % (len(page), worst, tol))

        errors = [e for e in wd.browser_log() if e.get("level") == "SEVERE"]
        errors += wd.js("return window.stylefillErrors")
        if errors:
            fail("console errors: %s" % errors)

        if args.screenshot:
            wd.js("document.getElementById('play').click()")  # play again: a figure mid-stride
            time.sleep(0.8)
            wd.js("document.getElementById('play').click()")
            wd.js("window.scrollTo(0, 0)")
            time.sleep(0.2)
            with open(args.screenshot, "wb") as f:
                f.write(wd.screenshot())
            print("screenshot: " + args.screenshot)
    finally:
        wd.close()
    print("report e2e: %d cells, %d clips embedded, clicked a generated cell, %d positions decoded alike, "
          "no console errors" % (len(cells), len(data["clips"]), len(mine)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
