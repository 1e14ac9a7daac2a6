#!/usr/bin/python3
"""The viewer page in a real browser: Debian's headless Chromium driven by Selenium against a
live `terrell serve` on 127.0.0.1 (a free port).

Steps, each with a screenshot under --out and the browser's console read after it (any error
fails the step; the one 4xx step allows exactly its own refused request in the network log):
  1. load the page: the first frame and its timing bar (beta 0);
  2. move the beta slider to 0.9 and 0.99: the image changes and its bytes equal what
     POST /v1/render returns for the request the page shows; arrows and +/- keys turn and speed up;
  3. drop a .glb (made here: a coloured cube) on the drop zone: listed, selected and rendered;
     the service then forgets it: the page uploads it again and renders; then a .gltf with
     its .bin, dropped together;
  4. type beta 1.2: the API's 422 is shown as the problem's detail;
  5. start a 6-frame batch from the current view: its bar reaches 100 % and its strip fills;
  6. a phone-sized viewport: nothing wider than the screen.
Exit 77 (a skip for ctest) when Chromium, chromedriver or Selenium is missing, unless
TERRELL_REQUIRE_BROWSER=1 (CI), which makes it a failure.
"""
import argparse
import base64
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

SKIP = 77
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def missing(why):
    if os.environ.get("TERRELL_REQUIRE_BROWSER") == "1":
        print(f"viewer test: FAILED: {why} (TERRELL_REQUIRE_BROWSER=1)")
        sys.exit(1)
    print(f"viewer test: SKIPPED: {why} (scripts/setup.sh installs chromium, chromium-driver, "
          "python3-selenium)")
    sys.exit(SKIP)


try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import WebDriverWait
except ImportError:
    missing("Selenium for /usr/bin/python3 is not installed")


def cube_parts():
    """A unit cube with a red base colour (24 vertices, 12 triangles): its glTF document (no
    buffer URI yet) and its binary buffer."""
    faces = [((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((-1, 0, 0), (0, 1, 0), (0, 0, -1)),
             ((0, 1, 0), (0, 0, 1), (1, 0, 0)), ((0, -1, 0), (0, 0, -1), (1, 0, 0)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    pos, nrm, idx = [], [], []
    for n, u, v in faces:
        base = len(pos) // 3
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos += [0.5 * (n[i] + su * u[i] + sv * v[i]) for i in range(3)]
            nrm += list(n)
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    pos_b = struct.pack(f"<{len(pos)}f", *pos)
    nrm_b = struct.pack(f"<{len(nrm)}f", *nrm)
    idx_b = struct.pack(f"<{len(idx)}H", *idx)
    binary = pos_b + nrm_b + idx_b
    binary += b"\0" * (-len(binary) % 4)
    doc = {
        "asset": {"version": "2.0", "generator": "terrell viewer test"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2,
                                    "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.1, 0.05, 1],
                                                "metallicFactor": 0, "roughnessFactor": 0.8}}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_b), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_b), "byteLength": len(nrm_b), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_b) + len(nrm_b), "byteLength": len(idx_b),
             "target": 34963}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"}],
    }
    return doc, binary


def cube_glb():
    doc, binary = cube_parts()
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


class Server:
    def __init__(self, terrell, out):
        self.data = tempfile.mkdtemp(prefix="terrell-viewer-")
        self.log_path = os.path.join(out, "serve.log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [terrell, "serve", "--host", "127.0.0.1", "--port", "0", "--workers", "2",
             "--data-dir", os.path.join(self.data, "batches"), "--log-format", "off"],
            stdout=self.log, stderr=subprocess.STDOUT)
        self.base = None
        deadline = time.time() + 120
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError("terrell serve exited: " + open(self.log_path).read())
            for line in open(self.log_path):
                if "listening on " in line:
                    port = line.split("listening on ")[1].split()[0].rsplit(":", 1)[1]
                    self.base = f"http://127.0.0.1:{port.strip(',;')}"
            if self.base:
                try:
                    urllib.request.urlopen(self.base + "/readyz", timeout=5)
                    return
                except (urllib.error.URLError, ConnectionError):
                    pass
            time.sleep(0.2)
        raise RuntimeError("terrell serve did not become ready")

    def post(self, path, body):
        req = urllib.request.Request(self.base + path, data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                return r.status, r.read(), dict(r.headers)
        except urllib.error.HTTPError as e:
            return e.code, e.read(), dict(e.headers)

    def stop(self):
        self.proc.terminate()
        try:
            code = self.proc.wait(timeout=60)
        finally:
            self.log.close()
            shutil.rmtree(self.data, ignore_errors=True)
        if code != 0:
            raise RuntimeError(f"terrell serve exited {code} after SIGTERM")


class Steps:
    def __init__(self, driver, server, out):
        self.d, self.server, self.out = driver, server, out
        self.failures = []
        self.n = 0
        self.state = {}

    def viewport(self, width, height, mobile=False):
        # The page's viewport exactly w x h (a window has a minimum width and its own frame).
        self.d.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
            "width": width, "height": height, "deviceScaleFactor": 1, "mobile": mobile})

    def wait(self, what, fn, timeout=90):
        try:
            return WebDriverWait(self.d, timeout, poll_frequency=0.1).until(lambda d: fn())
        except Exception as e:
            raise AssertionError(f"timed out waiting for {what}") from e

    def js(self, script, *args):
        return self.d.execute_script(script, *args)

    def frames(self):
        return int(self.js("return document.body.dataset.frames || '0'"))

    def shown_bytes(self):
        # The blob the page made its <img> from (the script's own `renderer`), read with a
        # FileReader: a fetch of the blob: URL would be a connection, which the page's policy
        # refuses.
        url = self.d.execute_async_script("""
            const done = arguments[0];
            const reader = new FileReader();
            reader.onload = () => done(reader.result);
            reader.onerror = () => done('');
            reader.readAsDataURL(renderer.blob);""")
        assert url.startswith("data:"), "the page holds no frame"
        return base64.b64decode(url.split(",", 1)[1])

    def shown_request(self):
        return json.loads(self.js("return document.getElementById('request-json').textContent"))

    def screenshot(self, name):
        path = os.path.join(self.out, f"{self.n:02d}-{name}.png")
        self.d.save_screenshot(path)
        return path

    def console_errors(self, allowed=()):
        bad = []
        for entry in self.d.get_log("browser"):
            if entry["level"] not in ("SEVERE", "ERROR"):
                continue
            if any(a in entry["message"] for a in allowed):
                continue
            bad.append(entry["message"])
        return bad

    def run(self, name, fn, allowed=()):
        self.n += 1
        t0 = time.time()
        try:
            fn(self)
            errors = self.console_errors(allowed)
            if errors:
                raise AssertionError("console errors: " + "; ".join(errors))
            print(f"viewer test: step {self.n} {name}: ok ({time.time() - t0:.1f} s)")
        except Exception as e:  # noqa: BLE001 - every failure is reported, then the next step runs
            self.failures.append(f"{name}: {e}")
            print(f"viewer test: step {self.n} {name}: FAILED: {e}")
            try:
                self.screenshot(name + "-failed")
            except Exception:  # noqa: BLE001
                pass

    def render_after(self, action, what):
        before = self.frames()
        action()
        self.wait(what, lambda: self.frames() > before and
                  self.js("return document.getElementById('busy').hidden"))
        # The newest request is the one shown (nothing waiting behind it).
        self.wait(what + " (settled)", lambda: json.loads(
            self.js("return document.getElementById('frame').dataset.request")) ==
            self.shown_request())

    def same_as_api(self):
        req = self.shown_request()
        status, body, _ = self.server.post("/v1/render", req)
        assert status == 200, f"POST /v1/render of the shown request: {status} {body[:200]!r}"
        shown = self.shown_bytes()
        assert shown == body, (f"the page's frame ({len(shown)} bytes) is not what POST "
                               f"/v1/render returns for its request ({len(body)} bytes)")
        return shown

    def set_slider_beta(self, beta):
        value = round(1000 * math.atanh(beta) / math.atanh(0.999))
        self.js("const s = document.getElementById('beta-slider'); s.value = arguments[0];"
                "s.dispatchEvent(new Event('input', {bubbles: true}));", str(value))


def step_load(s):
    with urllib.request.urlopen(s.server.base + "/", timeout=10) as r:
        csp = r.headers.get("Content-Security-Policy", "")
    for part in ("default-src 'none'", "script-src 'self'", "connect-src 'self'"):
        assert part in csp, f"CSP lacks {part}: {csp!r}"
    assert "unsafe-inline" not in csp
    s.d.get(s.server.base + "/")
    s.viewport(1280, 720)
    s.wait("the first frame", lambda: s.frames() >= 1)
    segments = s.js("return document.getElementById('timing-bar').children.length")
    assert segments >= 3, f"the timing bar has {segments} segments"
    s.state["beta0"] = s.shown_bytes()
    s.screenshot("beta-0")


def step_slider(s):
    for beta, name in ((0.9, "beta-0.9"), (0.99, "beta-0.99")):
        s.render_after(lambda: s.set_slider_beta(beta), f"the frame at beta {beta}")
        req = s.shown_request()
        assert abs(speed(req) - beta) < 2e-3, f"the request's |beta| is {speed(req)}"
        shown = s.same_as_api()
        assert shown != s.state["beta0"], "the frame did not change with beta"
        s.screenshot(name)
    yaw = float(s.d.find_element(By.ID, "yaw").get_attribute("value"))
    body = s.d.find_element(By.TAG_NAME, "body")
    s.render_after(lambda: body.send_keys(Keys.ARROW_LEFT), "a frame after ArrowLeft")
    turned = float(s.d.find_element(By.ID, "yaw").get_attribute("value"))
    assert abs(((turned - yaw + 540) % 360) - 180 - 5) < 1e-6, f"yaw {yaw} -> {turned}"
    before = speed(s.shown_request())
    s.render_after(lambda: body.send_keys("-"), "a frame after '-'")
    assert speed(s.shown_request()) < before, "'-' did not slow down"
    s.render_after(lambda: body.send_keys(Keys.ARROW_RIGHT), "a frame after ArrowRight")
    s.render_after(lambda: s.set_slider_beta(0.9), "the frame back at beta 0.9")
    s.same_as_api()


def drop_files(s, files):
    """Drops {name: bytes} on the page's drop zone, as a drag from a file manager would."""
    s.js("""
        const dt = new DataTransfer();
        for (const [name, b64] of Object.entries(arguments[0])) {
          const bytes = Uint8Array.from(atob(b64), c => c.charCodeAt(0));
          dt.items.add(new File([bytes], name));
        }
        document.getElementById('drop').dispatchEvent(
          new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));""",
         {name: base64.b64encode(data).decode() for name, data in files.items()})


def dropped_scene(s):
    """The scene id the shown request names, checked to be listed and selected."""
    req = s.shown_request()
    sid = req.get("scene", {}).get("id", "")
    assert sid.startswith("sha256:"), f"the request does not name the scene: {req}"
    listed = s.js("return [...document.getElementById('scene').options].map(o => o.value)")
    assert sid in listed, f"{sid} is not listed: {listed}"
    assert s.js("return document.getElementById('scene').value") == sid
    return sid


def step_drop(s):
    s.render_after(lambda: drop_files(s, {"cube.glb": cube_glb()}), "the dropped scene's frame")
    dropped_scene(s)
    s.state["scene"] = s.same_as_api()
    s.screenshot("dropped-glb")


def step_drop_gltf(s):
    # A .gltf and the buffer it names, dropped together: one multipart upload.
    doc, binary = cube_parts()
    doc["buffers"][0]["uri"] = "cube.bin"
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = [0.1, 0.3, 0.9, 1]
    files = {"cube.gltf": json.dumps(doc).encode(), "cube.bin": binary}
    s.render_after(lambda: drop_files(s, files), "the dropped .gltf's frame")
    sid = dropped_scene(s)
    assert sid != s.state["scene_id"], "the .gltf scene has the .glb's id"
    shown = s.same_as_api()
    assert shown != s.state["scene"], "the blue .gltf cube looks like the red .glb one"
    s.screenshot("dropped-gltf")


def step_lost_scene(s):
    # The service forgets the scene (as an eviction would, or another replica): the
    # page's next frame gets a 404, uploads the files again and renders.
    sid = s.shown_request()["scene"]["id"]
    s.state["scene_id"] = sid
    req = urllib.request.Request(s.server.base + "/v1/scenes/" + sid, method="DELETE")
    assert urllib.request.urlopen(req, timeout=30).status == 204
    s.render_after(lambda: s.set_slider_beta(0.5), "a frame of the forgotten scene")
    assert s.shown_request()["scene"]["id"] == sid
    with urllib.request.urlopen(s.server.base + "/v1/scenes/" + sid, timeout=30) as r:
        assert r.status == 200, "the scene was not uploaded again"
    s.same_as_api()


def step_problem(s):
    field = s.d.find_element(By.ID, "beta")
    before = int(s.js("return document.body.dataset.errors || '0'"))
    field.clear()
    field.send_keys("1.2", Keys.TAB)
    s.wait("the error", lambda: int(s.js("return document.body.dataset.errors || '0'")) > before)
    assert s.d.find_element(By.ID, "error").is_displayed()
    shown = s.js("return document.getElementById('error-detail').textContent")
    status, body, _ = s.server.post("/v1/render", s.shown_request())
    assert status == 422, f"POST of the shown request: {status}"
    detail = json.loads(body)["detail"]
    assert shown == detail, f"the page shows {shown!r}, the problem's detail is {detail!r}"
    s.screenshot("problem-detail")
    s.render_after(lambda: s.set_slider_beta(0.9), "a frame after the error")
    assert not s.d.find_element(By.ID, "error").is_displayed()


def step_batch(s):
    s.d.find_element(By.ID, "tab-batches").click()
    frames = s.d.find_element(By.ID, "batch-frames")
    frames.clear()
    frames.send_keys("6")
    s.d.find_element(By.ID, "batch-start").click()
    s.wait("the batch to start", lambda: "started " in
           s.d.find_element(By.ID, "batch-status").text)
    bid = s.d.find_element(By.ID, "batch-status").text.split()[1]
    card = f"#batch-list .batch[data-id='{bid}']"
    s.wait("the batch's bar at 100 %", lambda: s.js(
        f"const c = document.querySelector(\"{card}\");"
        "const p = c && c.querySelector('progress');"
        "return !!p && p.max === 6 && p.value === 6 && c.dataset.state === 'done'"), 300)
    s.wait("six thumbnails", lambda: s.js(
        f"const c = document.querySelector(\"{card}\");"
        "return [...c.querySelectorAll('.strip img')].filter(i => i.complete && "
        "i.naturalWidth > 0).length") == 6)
    assert s.js(f"return document.querySelector(\"{card} .totals\").children.length") >= 3
    s.screenshot("batches")


def step_phone(s):
    s.viewport(390, 844, mobile=True)
    s.d.find_element(By.ID, "tab-render").click()
    time.sleep(0.5)
    over = s.js("return document.documentElement.scrollWidth - window.innerWidth")
    wide = s.js("""return [...document.querySelectorAll('body *')]
        .filter(e => e.getBoundingClientRect().right > window.innerWidth + 1)
        .slice(0, 5).map(e => e.tagName + '#' + e.id + '.' + e.className)""")
    assert s.js("return window.innerWidth") == 390
    assert over <= 1, f"the page is {over} px wider than a 390 px viewport: {wide}"
    s.screenshot("phone")
    s.viewport(1280, 720)


def speed(req):
    return math.sqrt(sum(c * c for c in req.get("observer", {}).get("velocity", [0, 0, 0])))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--terrell", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    for path, what in ((CHROMIUM, "Chromium"), (CHROMEDRIVER, "chromedriver")):
        if not os.access(path, os.X_OK):
            missing(f"{what} ({path}) is not installed")
    os.makedirs(args.out, exist_ok=True)
    for f in os.listdir(args.out):
        if f.endswith(".png"):
            os.remove(os.path.join(args.out, f))
    start = time.time()
    server = Server(args.terrell, args.out)
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1280,720",
              "--hide-scrollbars", "--force-device-scale-factor=1", "--no-first-run"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)

    s = Steps(driver, server, args.out)
    try:
        s.run("load the page", step_load)
        s.run("beta slider", step_slider)
        s.run("drop a .glb", step_drop)
        s.run("a lost scene is uploaded again", step_lost_scene,
              allowed=("/v1/render - Failed to load resource: the server responded with a status of 404",))
        s.run("drop a .gltf with its .bin", step_drop_gltf)
        s.run("a 4xx shown as its detail", step_problem, allowed=("/v1/render - Failed to load resource: "
                                                             "the server responded with a status of 422",))
        s.run("a 6-frame batch", step_batch)
        s.run("phone-sized viewport", step_phone)
    finally:
        driver.quit()
        server.stop()
    took = time.time() - start
    if s.failures:
        print("viewer test: FAILED: " + " | ".join(s.failures))
        return 1
    print(f"viewer test: all {s.n} steps passed in {took:.1f} s; screenshots in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
