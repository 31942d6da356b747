"""Open a page in headless Chromium as a person would, over the DevTools protocol on a pipe
(--remote-debugging-pipe: no port, no extra package), and report what a person would see:
console errors, images that did not decode, requests that left the file, a screenshot.

    .venv/bin/python tests/browser.py runs/<run>/report.html docs/report.png
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = ("chromium", "chromium-browser", "google-chrome")


def chromium() -> str | None:
    return next((p for name in CHROMIUM if (p := shutil.which(name))), None)


@dataclass
class Visit:
    errors: list[str] = field(default_factory=list)  # console errors, exceptions, log errors
    requests: list[str] = field(default_factory=list)  # every URL the page asked for
    images: list[tuple[bool, int]] = field(default_factory=list)  # (complete, natural width)
    screenshot: bytes = b""


class _Pipe:
    def __init__(self, exe: str, profile: str):
        self.to_r, self.to_w = os.pipe()
        self.from_r, self.from_w = os.pipe()

        def fds() -> None:
            os.dup2(self.to_r, 3)
            os.dup2(self.from_w, 4)

        args = [exe, "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu"]
        args += ["--no-first-run", "--disable-extensions", f"--user-data-dir={profile}"]
        self.proc = subprocess.Popen(
            args,
            preexec_fn=fds,
            pass_fds=(3, 4),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(self.to_r)
        os.close(self.from_w)
        self.buf = b""
        self.next_id = 0
        self.events: list[dict] = []

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read(30.0)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._read(deadline - time.monotonic()))

    def _read(self, timeout: float) -> dict:
        while b"\0" not in self.buf:
            ready, _, _ = select.select([self.from_r], [], [], max(0.0, timeout))
            if not ready:
                raise TimeoutError("Chromium did not answer")
            chunk = os.read(self.from_r, 1 << 20)
            if not chunk:
                raise EOFError("Chromium closed the pipe")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\0", 1)
        return json.loads(line)

    def close(self) -> None:
        with contextlib.suppress(OSError, RuntimeError, TimeoutError, EOFError):
            self.send("Browser.close")
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        os.close(self.to_w)
        os.close(self.from_r)


def visit(page: Path, width: int = 1200, height: int = 1600) -> Visit:
    exe = chromium()
    if exe is None:
        raise FileNotFoundError("no chromium on PATH")
    with tempfile.TemporaryDirectory() as profile:
        cdp = _Pipe(exe, profile)
        try:
            return _visit(cdp, page.resolve().as_uri(), width, height)
        finally:
            cdp.close()


def _visit(cdp: _Pipe, url: str, width: int, height: int) -> Visit:
    target = cdp.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = cdp.send("Target.attachToTarget", {"targetId": target, "flatten": True})
    sid = session["sessionId"]
    for domain in ("Page", "Runtime", "Log", "Network"):
        cdp.send(f"{domain}.enable", session=sid)
    metrics = {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}
    cdp.send("Emulation.setDeviceMetricsOverride", metrics, session=sid)
    cdp.events.clear()
    cdp.send("Page.navigate", {"url": url}, session=sid)
    cdp.wait_for("Page.loadEventFired", 30.0)
    expression = "JSON.stringify(Array.from(document.images, i => [i.complete, i.naturalWidth]))"
    result = cdp.send(
        "Runtime.evaluate", {"expression": expression, "returnByValue": True}, session=sid
    )
    shot = cdp.send("Page.captureScreenshot", {"format": "png"}, session=sid)
    v = Visit(images=[tuple(x) for x in json.loads(result["result"]["value"])])
    v.screenshot = base64.b64decode(shot["data"])
    for e in cdp.events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            v.errors.append(" ".join(str(a.get("value", "")) for a in p.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            v.errors.append(p["exceptionDetails"].get("text", "exception"))
        elif method == "Log.entryAdded" and p["entry"].get("level") == "error":
            v.errors.append(p["entry"].get("text", ""))
        elif method == "Network.requestWillBeSent":
            v.requests.append(p["request"]["url"])
    return v


if __name__ == "__main__":
    page, out = Path(sys.argv[1]), Path(sys.argv[2])
    v = visit(page)
    out.write_bytes(v.screenshot)
    print(json.dumps({"errors": v.errors, "images": len(v.images), "requests": len(v.requests)}))
