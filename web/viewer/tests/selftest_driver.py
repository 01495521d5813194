#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# File: web/viewer/tests/selftest_driver.py
#
# Loads the viewer at --url with ?selftest=1&pause=1 in Debian's headless Chromium, driven over
# the DevTools protocol (python3-websocket), takes a screenshot at each of the page's checkpoints,
# and checks what the page measured:
#   - the planar 2-link arm (samples/planar_2link.urdf, l1 = l2 = 1 m) is drawn with its tip at
#     the FK closed form (l1 cos t1 + l2 cos(t1 + t2), l1 sin t1 + l2 sin(t1 + t2), 0) before
#     and after the sliders move to (0.5, 0.3), and the tip's orange marker is on screen where
#     the page says it is, and has left its old place;
#   - the manipulability shown is l1 l2 |sin t2|;
#   - the IK target at (1.2, 0.5, 0) is reached (SolveIk, then FK redrawn);
#   - the BVH walk plays (PlayMotion, 61 frames) and scrubbing shows the clip's configuration;
#   - two loads racing (the walk, then the planar arm while the walk's clip is fetched): the later
#     one wins, nothing of the walk lands afterwards, playback stopped;
#   - a URDF chosen in the file input while the walk plays is drawn with a slider per joint;
#   - the screenshots are not blank; no uncaught JS error, console error or failed request;
#   - with --robot=URDF: that robot chosen in the file input at the end, posed, the IK target
#     moved (converged) and the manipulability shown; its screenshot is --save_screenshot's.
# The URL is all it needs: the server's own --http_listen port (--http_static_dir), the stand-in
# web/viewer/devserver.py, or any origin. Prints one line per check and "N passed, N failed".
#
#   /usr/bin/python3 selftest_driver.py --url=http://127.0.0.1:PORT/ [--out_dir=DIR]
#       [--chromium=chromium] [--timeout_s=45] [--robot=../shared/models/urdf/panda.urdf]
#       [--save_screenshot=docs/viewer.png]

import argparse
import base64
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import signal
import urllib.error
import urllib.parse
import urllib.request

import websocket  # python3-websocket
from PIL import Image  # python3-pil

TIP_RGB = (0xFF, 0x88, 0x00)
BACKGROUND_RGB = (0x1D, 0x21, 0x26)


class Cdp:
    def __init__(self, ws_url, deadline):
        self.ws = websocket.create_connection(ws_url, timeout=10, suppress_origin=True)
        self.next_id = 0
        self.events = []
        self.deadline = deadline

    def call(self, method, **params):
        self.next_id += 1
        my_id = self.next_id
        self.ws.send(json.dumps({"id": my_id, "method": method, "params": params}))
        while True:
            if time.time() > self.deadline:
                raise TimeoutError("DevTools call %s: past the deadline" % method)
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError("%s: %s" % (method, msg["error"]))
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in r:
            raise RuntimeError("evaluate %s: %s" % (expression, r["exceptionDetails"]))
        return r["result"].get("value")


def start_chromium(binary, profile, deadline, log_path):
    args = [binary, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader", "--window-size=1280,800", "--hide-scrollbars",
            "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--disable-dev-shm-usage",
            "--disable-background-networking", "--disable-component-update",
            "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
            "--user-data-dir=" + profile, "about:blank"]
    log = open(log_path, "wb")
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    port_file = os.path.join(profile, "DevToolsActivePort")
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError("chromium exited with %d (log: %s)" % (proc.returncode, log.name))
        if os.path.exists(port_file):
            lines = open(port_file).read().split()
            if lines:
                return proc, int(lines[0])
        time.sleep(0.05)
    raise TimeoutError("chromium did not open its DevTools port")


def page_ws(port, deadline):
    while time.time() < deadline:
        try:
            with urllib.request.urlopen("http://127.0.0.1:%d/json/list" % port, timeout=5) as r:
                for t in json.load(r):
                    if t.get("type") == "page" and t.get("webSocketDebuggerUrl"):
                        return t["webSocketDebuggerUrl"]
        except OSError:
            pass
        time.sleep(0.1)
    raise TimeoutError("no page target in chromium")


def png_stats(png):
    img = Image.open(io.BytesIO(png)).convert("RGB")
    w, h = img.size
    small = img.resize((w // 4, h // 4))
    colours = len(set(small.getdata()))
    pixels = list(img.getdata())
    far = sum(1 for p in pixels if max(abs(p[i] - BACKGROUND_RGB[i]) for i in range(3)) > 24)
    return img, colours, far / float(len(pixels))


def near_colour(img, x, y, rgb, radius=3, tol=40):
    """Some pixel within radius of (x, y) (device pixels) is within tol of rgb on every channel."""
    w, h = img.size
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            px, py = int(round(x)) + dx, int(round(y)) + dy
            if 0 <= px < w and 0 <= py < h:
                p = img.getpixel((px, py))
                if all(abs(p[i] - rgb[i]) <= tol for i in range(3)):
                    return True
    return False


def drag_gizmo(cdp, where, pixels=70, steps=12):
    """A left-button mouse drag from the gizmo's X arrow outward along it."""
    hx, hy = where["handle"]
    cx, cy = where["center"]
    n = math.hypot(hx - cx, hy - cy) or 1.0
    dx, dy = (hx - cx) / n * pixels, (hy - cy) / n * pixels
    mouse = lambda kind, x, y, buttons: cdp.call(
        "Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left" if kind != "mouseMoved" or buttons else "none",
        buttons=buttons, clickCount=1 if kind != "mouseMoved" else 0, pointerType="mouse")
    mouse("mouseMoved", hx, hy, 0)
    mouse("mousePressed", hx, hy, 1)
    for k in range(1, steps + 1):
        mouse("mouseMoved", hx + dx * k / steps, hy + dy * k / steps, 1)
        time.sleep(0.03)
    mouse("mouseReleased", hx + dx, hy + dy, 0)


def post(base, method, body, content_type="application/json"):
    # Relative to the page, as the page calls it.
    req = urllib.request.Request(urllib.parse.urljoin(base, "v1/" + method), data=body,
                                 headers={"Content-Type": content_type}, method="POST")
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def http_contract(c, base):
    """The HTTP/JSON port's contract, without a browser (the same for the stand-in and the server)."""
    def as_json(b):
        try:
            return json.loads(b.decode("utf-8"))
        except Exception:
            return None
    st, b = post(base, "GetServerInfo", b"{}")
    j = as_json(b) or {}
    c.check(st == 200 and "kinematics.v1" in (j.get("apiVersions") or j.get("api_versions") or []),
            "HTTP: POST /v1/GetServerInfo {} -> 200 JSON", (st, b[:200]))
    st, b = post(base, "ForwardKinematics", b'{"inlineSkeleton": {"urdf": "<robot"}, "configurations": [0]}')
    j = as_json(b) or {}
    c.check(st == 400 and j.get("code") == 3 and j.get("message"),
            "HTTP: a bad skeleton -> 400 {code: 3 (INVALID_ARGUMENT), message}", (st, b[:200]))
    st, b = post(base, "ForwardKinematics", b'{"configurations": [0], "noSuchField": 1}')
    j = as_json(b) or {}
    c.check(st == 400 and j.get("code") == 3, "HTTP: an unknown JSON field -> 400 {code: 3}", (st, b[:200]))
    st, b = post(base, "ForwardKinematics", b'{not json')
    j = as_json(b) or {}
    c.check(st == 400 and j.get("code") == 3, "HTTP: a body that is not JSON -> 400 {code: 3}", (st, b[:200]))
    st, b = post(base, "NoSuchMethod", b"{}")
    j = as_json(b) or {}
    c.check(st in (404, 501) and j.get("code") == 12,
            "HTTP: an unknown method -> 404 or 501 {code: 12 (UNIMPLEMENTED)}", (st, b[:200]))


class Checks:
    def __init__(self):
        self.passed = 0
        self.failed = 0

    def check(self, ok, what, detail=""):
        if ok:
            self.passed += 1
            print("PASS %s" % what)
        else:
            self.failed += 1
            print("FAIL %s %s" % (what, detail))
        sys.stdout.flush()
        return ok


def close(a, b, tol):
    return a is not None and b is not None and len(a) == len(b) and all(
        abs(x - y) <= tol for x, y in zip(a, b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True, help="the viewer's page, e.g. http://127.0.0.1:8080/")
    ap.add_argument("--chromium", default=os.environ.get("CHROMIUM", "chromium"))
    ap.add_argument("--out_dir", default="")
    ap.add_argument("--timeout_s", type=float, default=45.0)
    ap.add_argument("--upload", default=os.path.join(
        os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))),
        "samples", "two_arm.urdf"), help="the URDF chosen in the page's file input")
    ap.add_argument("--robot", default="", help="a URDF (e.g. ../shared/models/urdf/panda.urdf) "
                    "chosen in the file input at the end, posed, IK target on: the README's picture")
    ap.add_argument("--save_screenshot", default="",
                    help="copy the final screenshot here (the --robot one when given)")
    args = ap.parse_args()

    # A SIGTERM (timeout(1)) still runs the finally blocks below, so Chromium does not outlive us.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(124))
    t0 = time.time()
    deadline = t0 + args.timeout_s
    work = tempfile.mkdtemp(prefix="viewer-selftest-")
    out_dir = args.out_dir or work
    os.makedirs(out_dir, exist_ok=True)
    profile = os.path.join(work, "profile")
    os.makedirs(profile)
    c = Checks()
    proc = None
    shots = {}
    result = None
    try:
        proc, port = start_chromium(args.chromium, profile, deadline,
                                    os.path.join(out_dir, "chromium.log"))
        cdp = Cdp(page_ws(port, deadline), deadline)
        print("chromium up at %.1f s" % (time.time() - t0), flush=True)
        cdp.call("Runtime.enable")
        cdp.call("Log.enable")
        cdp.call("Page.enable")
        cdp.call("Network.enable")
        cdp.call("Emulation.setDeviceMetricsOverride", width=1280, height=800, deviceScaleFactor=1,
                 mobile=False)
        sep = "&" if "?" in args.url else "?"
        cdp.call("Page.navigate", url=args.url + sep + "selftest=1&pause=1" + ("&robot=1" if args.robot else ""))
        title = ""
        while time.time() < deadline:
            title = cdp.evaluate("document.title") or ""
            if title.startswith("selftest: checkpoint "):
                name = title[len("selftest: checkpoint "):]
                if name not in shots:
                    png = base64.b64decode(cdp.call("Page.captureScreenshot", format="png")["data"])
                    shots[name] = png
                    print("checkpoint %s at %.1f s" % (name, time.time() - t0), flush=True)
                    with open(os.path.join(out_dir, "viewer-%s.png" % name), "wb") as f:
                        f.write(png)
                    if name in ("upload", "robot-upload"):
                        root = cdp.call("DOM.getDocument")["root"]["nodeId"]
                        node = cdp.call("DOM.querySelector", nodeId=root, selector="#file")["nodeId"]
                        cdp.call("DOM.setFileInputFiles", nodeId=node, files=[
                            os.path.abspath(args.upload if name == "upload" else args.robot)])
                    if name == "drag":
                        drag_gizmo(cdp, json.loads(cdp.evaluate(
                            "document.getElementById('selftest').textContent"))["checkpoints"][-1])
                    cdp.evaluate("window.__selftestResume = %s" % json.dumps(name))
            elif title in ("selftest: done",) or title.startswith("selftest: failed"):
                break
            time.sleep(0.05)
        text = cdp.evaluate("document.getElementById('selftest').textContent") or "{}"
        result = json.loads(text) if text else {}
        with open(os.path.join(out_dir, "selftest.json"), "w") as f:
            json.dump(result, f, indent=1)
        events = cdp.events
        try:
            cdp.call("Browser.close")
        except Exception:
            pass
    except Exception as e:  # no browser, no page, a deadline: one failure, said plainly
        c.check(False, "browser session", "%s: %s" % (type(e).__name__, e))
        print("%d passed, %d failed" % (c.passed, c.failed))
        if not args.out_dir:
            shutil.rmtree(work, ignore_errors=True)
        return 1
    finally:
        if proc is not None:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)

    c.check(title == "selftest: done", "page self-test finished", "title=%r failure=%s" % (
        title, (result or {}).get("failure")))
    if not result:
        print("%d passed, %d failed" % (c.passed, c.failed + 1))
        return 1

    # No JS errors: the page's own collector and the DevTools events.
    exceptions = [e["params"]["exceptionDetails"] for e in events if e["method"] == "Runtime.exceptionThrown"]
    console_errors = [e["params"] for e in events if e["method"] == "Runtime.consoleAPICalled"
                      and e["params"].get("type") in ("error", "assert")]
    log_errors = [e["params"]["entry"] for e in events if e["method"] == "Log.entryAdded"
                  and e["params"]["entry"].get("level") == "error"]
    failed_requests = [e["params"] for e in events if e["method"] == "Network.loadingFailed"]
    # The page's one deliberate error: GetSkeleton of an unknown id (404), logged by the browser.
    expected = lambda url, status: url.endswith("/v1/GetSkeleton") and status == 404
    http_errors = [e["params"]["response"]["url"] + " " + str(e["params"]["response"]["status"])
                   for e in events if e["method"] == "Network.responseReceived"
                   and e["params"]["response"]["status"] >= 400
                   and not expected(e["params"]["response"]["url"], e["params"]["response"]["status"])]
    expected_404s = sum(1 for e in events if e["method"] == "Network.responseReceived"
                        and expected(e["params"]["response"]["url"], e["params"]["response"]["status"]))
    if expected_404s == 1:  # the browser logs "Failed to load resource: ... 404" for it
        log_errors = [x for x in log_errors if not (
            x.get("source") == "network" and str(x.get("url", "")).endswith("/v1/GetSkeleton")
            and "404" in x.get("text", ""))]
    c.check(not result.get("errors"), "no uncaught error in the page", result.get("errors"))
    c.check(not exceptions, "no exception reported by DevTools", exceptions[:3])
    c.check(not console_errors, "no console error", console_errors[:3])
    c.check(not log_errors, "no error in the browser log", log_errors[:3])
    c.check(not failed_requests and not http_errors, "every request answered 2xx",
            (failed_requests[:3], http_errors[:3]))

    nf = result.get("notFound") or {}
    c.check(nf.get("thrown") and nf.get("httpStatus") == 404 and nf.get("code") == 5
            and "is not registered" in (nf.get("message") or ""),
            "unknown skeleton id: HTTP 404, {code: 5 (NOT_FOUND), message: '... is not registered ...'}", nf)
    http_contract(c, args.url)

    l1 = l2 = 1.0
    def fk(t1, t2):
        return [l1 * math.cos(t1) + l2 * math.cos(t1 + t2), l1 * math.sin(t1) + l2 * math.sin(t1 + t2), 0.0]

    arm = result.get("arm") or {}
    before, after = arm.get("before") or {}, arm.get("after") or {}
    c.check(arm.get("joints") == ["theta1", "theta2"] and arm.get("sliders") == 2,
            "planar_2link registered with a slider per joint", arm)
    c.check(close(before.get("tip"), fk(0, 0), 1e-9), "drawn tip at q=(0,0) is FK's closed form",
            before.get("tip"))
    c.check(close(after.get("q"), [0.5, 0.3], 1e-12), "sliders set q=(0.5,0.3)", after.get("q"))
    c.check(close(after.get("tip"), fk(0.5, 0.3), 1e-9), "drawn tip at q=(0.5,0.3) is FK's closed form",
            after.get("tip"))
    zeroed = arm.get("zeroed") or {}
    c.check(close(zeroed.get("q"), [0, 0], 0) and close(zeroed.get("tip"), fk(0, 0), 1e-9),
            "zero button: q=(0,0), tip redrawn at (2, 0, 0)", zeroed)
    m = arm.get("manipulability") or {}
    c.check(m.get("taskRows") == 2 and abs(m.get("w", -1) - l1 * l2 * abs(math.sin(0.3))) < 1e-9,
            "manipulability = l1 l2 |sin t2| (2-D task)", m)

    dpr = result.get("devicePixelRatio", 1)
    p0, p1 = before.get("page"), after.get("page")
    moved = p0 and p1 and math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    c.check(moved and moved > 20, "tip moved on screen by more than 20 px", (p0, p1))
    for name, p, other in (("arm0", p0, p1), ("arm1", p1, p0)):
        png = shots.get(name)
        if not c.check(png is not None, "screenshot at checkpoint %s" % name):
            continue
        img, colours, frac = png_stats(png)
        c.check(colours > 50 and frac > 0.02, "screenshot %s is not blank" % name,
                "colours=%d non-background=%.4f" % (colours, frac))
        c.check(p and near_colour(img, p[0] * dpr, p[1] * dpr, TIP_RGB),
                "tip marker drawn at the tip's screen position in %s" % name, p)
        c.check(other and not near_colour(img, other[0] * dpr, other[1] * dpr, TIP_RGB, radius=1),
                "no tip marker at the other position in %s" % name, other)

    ik = result.get("ik") or {}
    res = ik.get("result") or {}
    c.check(res.get("converged") is True and close(ik.get("tip"), [1.2, 0.5, 0.0], 1e-4),
            "IK target (1.2, 0.5, 0) reached, tip redrawn there", (res, ik.get("tip")))

    drag = result.get("drag") or {}
    dres = drag.get("result") or {}
    dfrom, dto = drag.get("from"), drag.get("to")
    c.check(dfrom and dto and dto[0] - dfrom[0] > 0.05 and abs(dto[1] - dfrom[1]) < 1e-9
            and abs(dto[2] - dfrom[2]) < 1e-9, "mouse drag moved the IK target along +x", (dfrom, dto))
    c.check(drag.get("solves", 0) >= 1 and dres.get("converged") is True
            and close(drag.get("tip"), dto, 1e-4), "SolveIk ran while dragging; the tip followed",
            (drag.get("solves"), dres, drag.get("tip")))

    bvh = result.get("bvh") or {}
    mo = bvh.get("motion") or {}
    c.check(bvh.get("up") == "y" and mo.get("clipFrames") == 61 and mo.get("count") == 61,
            "walk_cycle.bvh: 61 frames played (PlayMotion), drawn +y up", bvh)
    c.check(bvh.get("id") and mo.get("skeletonId") == bvh.get("id"), "PlayMotion's skeleton is RegisterSkeleton's", mo)
    seek = bvh.get("seek") or {}
    c.check(mo.get("configs") and close(seek.get("tip"), seek.get("playMotionTip"), 1e-9),
            "scrubbed frame 30: FK of the clip's configuration = PlayMotion's pose", seek)
    played = bvh.get("played") or {}
    c.check(played.get("frame", 0) >= 3 and played.get("label") == "Pause",
            "Play advanced the timeline in real time", played)
    race = result.get("race") or {}
    later = race.get("later") or {}
    c.check(race.get("outcomes") == ["Superseded", "ok"] and race.get("name") == "planar_2link"
            and race.get("sliders") == 2 and race.get("frames") == len(arm.get("frames") or [None])
            and not race.get("motion") and not race.get("playing") and race.get("playDisabled")
            and close(race.get("tip"), fk(0, 0), 1e-9) and later.get("name") == "planar_2link"
            and later.get("sliders") == 2 and not later.get("motion") and close(later.get("tip"), fk(0, 0), 1e-9),
            "two loads racing while the walk plays (walk, then planar_2link): the later wins, "
            "the walk's late steps are dropped, playback stopped", race)
    up = result.get("upload") or {}
    c.check(up.get("name") == "two_arm" and up.get("nq", 0) >= 2 and up.get("sliders") == up.get("nq")
            and up.get("tip") is not None and up.get("playingBefore") is True and up.get("playing") is False
            and up.get("motion") is False,
            "a URDF chosen in the file input while the walk plays: registered and drawn, "
            "a slider per joint, playback stopped", up)
    png = shots.get("bvh")
    if c.check(png is not None, "screenshot at checkpoint bvh"):
        img, colours, frac = png_stats(png)
        c.check(colours > 50 and frac > 0.02, "screenshot bvh is not blank",
                "colours=%d non-background=%.4f" % (colours, frac))
        if args.save_screenshot and not args.robot:
            shutil.copyfile(os.path.join(out_dir, "viewer-bvh.png"), args.save_screenshot)
    if args.robot:
        robot = result.get("robot") or {}
        rres = robot.get("result") or {}
        rm = robot.get("manipulability") or {}
        c.check(rres.get("converged") is True and rm.get("w", 0) > 0 and rm.get("taskRows") == 3,
                "robot %s: IK target reached, manipulability shown (3-D task)" % os.path.basename(args.robot),
                robot)
        png = shots.get("robot")
        if c.check(png is not None, "screenshot at checkpoint robot"):
            img, colours, frac = png_stats(png)
            c.check(colours > 50 and frac > 0.02, "screenshot robot is not blank",
                    "colours=%d non-background=%.4f" % (colours, frac))
            if args.save_screenshot:
                shutil.copyfile(os.path.join(out_dir, "viewer-robot.png"), args.save_screenshot)

    print("self-test: %.1f s, %s requests, page-side ForwardKinematics round trip %s ms; "
          "per-method last round trip (ms): %s" % (
        time.time() - t0, (result.get("stats") or {}).get("calls"), result.get("fkRoundTripMs"),
        json.dumps({k: round(v, 1) for k, v in ((result.get("stats") or {}).get("byMethodMs") or {}).items()})))
    shutil.rmtree(work, ignore_errors=True)
    print("%d passed, %d failed" % (c.passed, c.failed))
    return 0 if c.failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
