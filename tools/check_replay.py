"""Look at a run's replay in a real browser: ``auv replay RUN --web`` in headless Chromium.

    .venv/bin/python tools/check_replay.py runs/rudder_steps-<time> [--out docs]
    .venv/bin/python tools/check_replay.py --live rudder_steps [--warp 1]   (docs/live_view.png)

It starts ``auv replay RUN --web`` (the web viewer on 127.0.0.1), opens the printed URL in
Debian's ``chromium`` running headless with software rendering, and drives it through the
DevTools protocol (a websocket, spoken here over a plain socket: no extra dependency). It
waits until the viewer has drawn the recording (two screenshots in a row alike after the page
stopped changing), saves ``replay_<tab>.png`` of each of the four plot tabs (it clicks the tab
titles, found in the tab bar of the screenshot) and prints how long the data took to appear.
Not run in CI: it needs ``apt-get install chromium`` and a few minutes of software rendering on
two cores.

Chromium headless as root needs ``--no-sandbox``; the other flags keep it off the network and
on SwiftShader's software WebGL.
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

from bus.children import terminate

ROOT = Path(__file__).resolve().parents[1]
TABS = ("mission", "attitude", "rates", "tracking")
#: Where the latest screenshot of a wait is kept (``--progress``), to look at a slow page.
PROGRESS: Path | None = None
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--use-angle=swiftshader",
                  "--enable-unsafe-swiftshader", "--mute-audio", "--hide-scrollbars")


# ---------------------------------------------------------------------------- DevTools
class DevTools:
    """A DevTools protocol session over one websocket (RFC 6455 client, text frames)."""

    def __init__(self, ws_url: str, timeout: float = 120.0) -> None:
        rest = ws_url.split("://", 1)[1]
        hostport, path = rest.split("/", 1)
        host, port = hostport.rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("DevTools closed the connection during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ConnectionError(f"DevTools refused the websocket: {head[:200]!r}")
        self._buf = head.split(b"\r\n\r\n", 1)[1]
        self._id = 0
        self.events: list[dict] = []

    def _read(self, n: int) -> bytes:
        while len(self._buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise ConnectionError("DevTools closed the connection")
            self._buf += chunk
        out, self._buf = self._buf[:n], self._buf[n:]
        return out

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + n.to_bytes(2, "big")
        else:
            head += bytes([0x80 | 127]) + n.to_bytes(8, "big")
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + body)

    def _message(self) -> dict:
        parts = []
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = int.from_bytes(self._read(2), "big")
            elif n == 127:
                n = int.from_bytes(self._read(8), "big")
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 0x9:  # ping
                self._send_frame(0xA, payload)
                continue
            if opcode == 0x8:
                raise ConnectionError("DevTools closed the websocket")
            parts.append(payload)
            if b0 & 0x80:
                return json.loads(b"".join(parts))

    def call(self, method: str, **params) -> dict:
        """Send a command and return its result (events met meanwhile are kept)."""
        self._id += 1
        self._send_frame(0x1, json.dumps({"id": self._id, "method": method,
                                          "params": params}).encode())
        while True:
            msg = self._message()
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def screenshot(self, tries: int = 10) -> bytes:
        """The page as PNG bytes (retried while a navigation is being committed)."""
        for k in range(tries):
            try:
                return base64.b64decode(self.call("Page.captureScreenshot",
                                                  format="png")["data"])
            except RuntimeError as exc:
                if "Not attached" not in str(exc) or k == tries - 1:
                    raise
                time.sleep(1.0)
        raise AssertionError("unreachable")

    def click(self, x: float, y: float) -> None:
        """A left click at page pixel (x, y), as pointer and mouse events on the viewer's
        canvas. (``Input.dispatchMouseEvent`` hovers the tab but the viewer, which reads its
        input once a frame, sees no click in it when frames are seconds apart.)"""
        js = f"""(() => {{
          const c = document.elementFromPoint({x}, {y}) || document.querySelector('canvas');
          const o = {{clientX: {x}, clientY: {y}, bubbles: true, pointerId: 1,
                     pointerType: 'mouse', isPrimary: true, button: 0, buttons: 1}};
          const u = Object.assign({{}}, o, {{buttons: 0}});
          c.dispatchEvent(new PointerEvent('pointermove', u));
          c.dispatchEvent(new PointerEvent('pointerdown', o));
          c.dispatchEvent(new MouseEvent('mousedown', o));
          c.dispatchEvent(new PointerEvent('pointerup', u));
          c.dispatchEvent(new MouseEvent('mouseup', u));
          c.dispatchEvent(new MouseEvent('click', u));
          return c.tagName; }})()"""
        self.call("Runtime.evaluate", expression=js)


# ---------------------------------------------------------------------------- images
def _pixels(png: bytes):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def alike(a: bytes, b: bytes, tol: float = 0.002) -> bool:
    """True when two screenshots differ in at most ``tol`` of their pixels."""
    pa, pb = _pixels(a), _pixels(b)
    if pa.shape != pb.shape:
        return False
    changed = (abs(pa - pb).max(axis=2) > 24).mean()
    return bool(changed <= tol)


#: Colours of the layout (apps.logger.layout): plot lines and the 3-D track.
PLOT_BLUE, PLOT_ORANGE, TRACK_BLUE = (31, 119, 180), (255, 127, 14), (0, 160, 255)


def colour_pixels(png: bytes, rgb: tuple, x0: float = 0.0, x1: float = 1.0,
                  tol: int = 40) -> int:
    """Pixels within ``tol`` of ``rgb`` between the fractions ``x0``–``x1`` of the width."""
    px = _pixels(png)
    w = px.shape[1]
    part = px[:, int(x0 * w):int(x1 * w)]
    return int((abs(part - np.asarray(rgb)).max(axis=2) <= tol).sum())


def drawn(png: bytes, split: float = 0.4) -> dict:
    """What of the recording a screenshot shows: plot lines right of ``split`` (blue and
    orange series) and the track left of it, in pixels."""
    return {"plot_blue": colour_pixels(png, PLOT_BLUE, split),
            "plot_orange": colour_pixels(png, PLOT_ORANGE, split),
            "track": colour_pixels(png, TRACK_BLUE, 0.0, split)}


def find_tabs(png: bytes, x0: int, n: int = 4) -> list[tuple[int, int]]:
    """Centres (x, y) of the ``n`` tab titles in the tab bar right of ``x0`` (page pixels).

    The tab bar is the topmost band of five rows, right of ``x0``, whose ink (pixels unlike
    the row's background) falls into at least ``n`` runs at least 30 px wide, separated by
    gaps over 12 px: the titles (an icon and words each), then the view's buttons.
    """
    px = _pixels(png)
    for y in range(24, px.shape[0] // 4):
        band = px[y - 2:y + 3, x0:]
        vals, counts = np.unique(band[2].reshape(-1, 3), axis=0, return_counts=True)
        ink = (abs(band - vals[counts.argmax()]).max(axis=2) > 60).any(axis=0)
        xs = np.nonzero(ink)[0]
        if xs.size < 2:
            continue
        runs = np.split(xs, np.nonzero(np.diff(xs) > 12)[0] + 1)
        wide = [r for r in runs if r[-1] - r[0] >= 30]
        if len(wide) >= n and all(r is w for r, w in zip(runs[:n], wide[:n], strict=True)):
            return [(int(x0 + (r[0] + r[-1]) / 2), y) for r in wide[:n]]
    return []


# ---------------------------------------------------------------------------- processes
def _start(argv: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen(argv, start_new_session=True, **kw)


def _stop(p: subprocess.Popen | None) -> None:
    terminate(p, 10.0, group=True)


def _log_of(run: Path) -> Path:
    if run.is_file():
        return run
    for ext in ("rrd", "alog"):
        found = sorted(run.glob(f"*.{ext}"))
        if found:
            return found[0]
    raise SystemExit(f"check_replay: no .rrd or .alog in {run}")


def _replay_url(proc: subprocess.Popen, timeout: float, prefix: str = "") -> str:
    deadline = time.monotonic() + timeout
    line = ""
    while time.monotonic() < deadline and proc.poll() is None:
        line = proc.stdout.readline().strip()
        if line.startswith(prefix + "http"):
            return line[len(prefix):]
    raise SystemExit(f"check_replay: auv replay --web printed no URL ({line!r})")


def _devtools_url(profile: Path, proc: subprocess.Popen, timeout: float = 60.0) -> str:
    marker = profile / "DevToolsActivePort"
    deadline = time.monotonic() + timeout
    while not marker.exists() or len(marker.read_text().splitlines()) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit("check_replay: chromium did not start (is it installed?)")
        time.sleep(0.1)
    port = marker.read_text().splitlines()[0]
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as r:
        pages = [t for t in json.load(r) if t.get("type") == "page"]
    return pages[0]["webSocketDebuggerUrl"]


def _browser(chromium: str, tmp: Path, width: int, height: int, timeout: float
             ) -> tuple[subprocess.Popen, DevTools]:
    """Headless Chromium on about:blank at ``width`` × ``height``, and its DevTools page."""
    profile = tmp / "profile"
    browser = _start([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                      "--remote-debugging-port=0", f"--window-size={width},{height}",
                      "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    dt = DevTools(_devtools_url(profile, browser), timeout=timeout)
    dt.call("Page.enable")
    dt.call("Emulation.setDeviceMetricsOverride", width=width, height=height,
            deviceScaleFactor=1, mobile=False)
    return browser, dt


# ---------------------------------------------------------------------------- the check
def wait_drawn(dt: DevTools, timeout: float, every: float, say, need=None
               ) -> tuple[bytes, float]:
    """Screenshots every ``every`` s until the data are drawn (``need(png)`` true, by default
    blue and orange plot lines on the right) and two screenshots in a row are alike; returns
    the last one and the seconds taken."""
    need = need or (lambda png: min(drawn(png)["plot_blue"], drawn(png)["plot_orange"]) > 200)
    t0 = time.monotonic()
    prev = None
    while time.monotonic() - t0 < timeout:
        cur = dt.screenshot()
        if prev is not None and need(cur) and alike(prev, cur):
            return cur, time.monotonic() - t0
        say(f"  drawing ({time.monotonic() - t0:.0f} s): {drawn(cur)}")
        if PROGRESS is not None:
            PROGRESS.write_bytes(cur)
        prev = cur
        time.sleep(every)
    raise SystemExit(f"check_replay: the data were not drawn within {timeout:g} s")


def check(run: Path, out: Path, width: int, height: int, timeout: float, every: float,
          say=print) -> dict:
    """Open the replay, wait for the data, save one screenshot per tab; returns timings."""
    log = _log_of(run)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("check_replay: chromium not found (apt-get install -y chromium)")
    out.mkdir(parents=True, exist_ok=True)
    replay = browser = None
    result: dict = {"log": str(log)}
    with tempfile.TemporaryDirectory(prefix="check-replay-") as tmp:
        try:
            t0 = time.monotonic()
            replay = _start([sys.executable, "-m", "apps.cli", "replay", str(log), "--web"],
                            stdout=subprocess.PIPE, text=True, cwd=ROOT)
            url = _replay_url(replay, timeout)
            result["url"] = url
            result["replay_start_s"] = round(time.monotonic() - t0, 1)
            say(f"replay serving at {url} after {result['replay_start_s']} s")
            browser, dt = _browser(chromium, Path(tmp), width, height, timeout)
            t1 = time.monotonic()
            dt.call("Page.navigate", url=url)
            shot, took = wait_drawn(dt, timeout, every, say, need=lambda png: min(
                drawn(png)["plot_blue"], drawn(png)["plot_orange"], 4 * drawn(png)["track"]) > 200)
            result["drawn_s"] = round(time.monotonic() - t1, 1)
            say(f"drawn {result['drawn_s']} s after opening the page")
            tabs = find_tabs(shot, x0=int(width * 0.4))
            result["tabs_found"] = len(tabs)
            if len(tabs) < len(TABS):
                (out / "replay_open.png").write_bytes(shot)
                say(f"found {len(tabs)} tab titles, expected {len(TABS)}: saved the page only "
                    f"({out / 'replay_open.png'})")
                return result
            for name, (x, y) in zip(TABS, tabs, strict=False):
                before = shot
                dt.click(x, y)
                changed = lambda png, b=before: (not alike(png, b)  # noqa: E731
                                                 and min(drawn(png)["plot_blue"],
                                                         drawn(png)["plot_orange"]) > 200)
                shot, took = wait_drawn(dt, timeout, every, say,
                                        need=changed if name != TABS[0] else None)
                path = out / f"replay_{name}.png"
                path.write_bytes(shot)
                say(f"tab {name}: {path} (drawn in {took:.0f} s)")
            result["saved"] = [f"replay_{n}.png" for n in TABS]
            return result
        finally:
            _stop(browser)
            _stop(replay)


def check_live(mission: str, out: Path, width: int, height: int, timeout: float, every: float,
               warp: float, after_s: float = 90.0, say=print) -> dict:
    """Fly ``mission`` with ``auv launch --warp W --view web``, open the printed URL while it
    flies and save ``live_view.png`` once the plots are drawn and ``after_s`` (s, wall) have
    passed since the page opened (the mission still flying)."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("check_replay: chromium not found (apt-get install -y chromium)")
    out.mkdir(parents=True, exist_ok=True)
    launch = browser = None
    result: dict = {"mission": mission, "warp": warp}
    with tempfile.TemporaryDirectory(prefix="check-live-") as tmp:
        try:
            launch = _start([sys.executable, "-m", "apps.cli", "launch", mission, "--warp",
                             str(warp), "--view", "web", "--out", str(Path(tmp) / "run")],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            cwd=ROOT)
            url = _replay_url(launch, timeout, prefix="view: ")
            result["url"] = url
            browser, dt = _browser(chromium, Path(tmp), width, height, timeout)
            t0 = time.monotonic()
            dt.call("Page.navigate", url=url)
            # a live page keeps changing: shoot once the plots are there and `after_s` passed
            while True:
                shot = dt.screenshot()
                d = drawn(shot)
                if min(d["plot_blue"], d["plot_orange"], 4 * d["track"]) > 200 \
                        and time.monotonic() - t0 >= after_s:
                    break
                if time.monotonic() - t0 > timeout or launch.poll() is not None:
                    raise SystemExit(f"check_replay: nothing drawn while the mission flew ({d})")
                say(f"  drawing ({time.monotonic() - t0:.0f} s): {d}")
                time.sleep(every)
            result["drawn_s"] = round(time.monotonic() - t0, 1)
            result["mission_running"] = launch.poll() is None
            (out / "live_view.png").write_bytes(shot)
            result["saved"] = ["live_view.png"]
            say(f"live view drawn {result['drawn_s']} s after opening: {out / 'live_view.png'}")
            return result
        finally:
            _stop(browser)
            _stop(launch)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, nargs="?", help="run folder, .rrd or .alog")
    p.add_argument("--live", metavar="MISSION", default=None,
                   help="instead: fly MISSION with auv launch --view web and shoot it live")
    p.add_argument("--warp", type=float, default=1.0, help="--live: the mission's warp")
    p.add_argument("--after", type=float, default=90.0,
                   help="--live: seconds after opening the page to take the screenshot")
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="folder of the screenshots")
    p.add_argument("--width", type=int, default=1600)
    p.add_argument("--height", type=int, default=1000)
    p.add_argument("--timeout", type=float, default=600.0,
                   help="seconds allowed for each wait (software rendering on 2 cores is slow)")
    p.add_argument("--every", type=float, default=5.0, help="seconds between screenshots")
    p.add_argument("--progress", type=Path, default=None, metavar="PNG",
                   help="keep the latest screenshot of every wait in this file")
    args = p.parse_args(argv)
    global PROGRESS
    PROGRESS = args.progress
    if args.live:
        res = check_live(args.live, args.out, args.width, args.height, args.timeout,
                         args.every, args.warp, args.after)
    elif args.run is None:
        p.error("give a run folder, or --live MISSION")
    else:
        res = check(args.run, args.out, args.width, args.height, args.timeout, args.every)
    print(json.dumps(res))
    return 0 if res.get("saved") else 1


if __name__ == "__main__":
    raise SystemExit(main())
