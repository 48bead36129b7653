"""The 3D view's frame and interaction times, in headless Chromium with software GL.

The view's bundle runs in a bare page (no Jupyter): a small host here plays anywidget's
part (a model with traits and custom messages) and bridges the view's intents to a real
:class:`TabbyWidget` in this process through Playwright. Chromium draws with SwiftShader
(``--use-angle=swiftshader``), i.e. on the CPU: times are upper bounds of what a GPU gives.

Measured, per mesh size (sphere meshes of ~100k and ~1M faces):

- ``first frame``: traits set -> ``render`` -> first frame drawn (decode, creased normals,
  BVH, first draw);
- ``camera frame``: median interval between drawn frames while the camera moves every
  frame (``idle frame``: the same page with nothing to draw, the machine's frame pacing;
  ``bare WebGL``: the same triangles drawn by a minimal WebGL2 program on a canvas of the
  same size, the baseline of the ``camera / bare`` ratio);
- ``hover``: one pointer move over the part (BVH raycast + candidate-region highlight);
- ``drag shadow``: one pointer move while dragging a palette element (raycast, bend the
  element onto the surface, new preview geometry) -- target: under 16 ms (display rate);
- ``drop -> exact``: pointer up -> the kernel's placement and exact shadow drawn -- target
  100 ms: the kernel's time until the message with the exact shadows is sent (Jupyter's
  comm sends it then; the suggestions follow in a second message), plus the browser's
  part measured through this bridge (Playwright's CDP transfer included: an upper bound).

    python benchmarks/bench_view.py [--quick | --smoke]

``--quick`` skips the 1M mesh; ``--smoke`` (the test suite) uses ~20k faces.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

import tabby_widget as tw
from tabby_widget.widget import TabbyWidget

ROOT = Path(__file__).resolve().parents[1]
BUNDLE = ROOT / "tabby_widget" / "static" / "widget.js"
CHROMIUM = Path(os.environ.get("TABBY_CHROMIUM", "/usr/bin/chromium"))
ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]
ORIGIN = "http://tabby.bench"

# A minimal anywidget host: a model whose traits Python sets, `render` from the bundle.
PAGE = """<!doctype html><html><body style="margin:0;width:900px">
<div id="host"></div>
<script type="module">
import widget from "/widget.js";
function decode(v) {
  if (v && typeof v === "object" && "__b64__" in v) {
    const s = atob(v.__b64__); const b = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
    return new DataView(b.buffer);
  }
  if (Array.isArray(v)) return v.map(decode);
  if (v && typeof v === "object") return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, decode(x)]));
  return v;
}
class Model {
  constructor() { this.state = {}; this.handlers = new Map(); }
  get(name) { return this.state[name]; }
  on(event, fn) { if (!this.handlers.has(event)) this.handlers.set(event, []); this.handlers.get(event).push(fn); }
  off(event, fn) { const l = this.handlers.get(event); if (l) this.handlers.set(event, l.filter((f) => f !== fn)); }
  emit(event, ...args) { for (const fn of this.handlers.get(event) ?? []) fn(...args); }
  apply(changes) {
    for (const [k, v] of Object.entries(changes)) this.state[k] = decode(v);
    for (const k of Object.keys(changes)) this.emit(`change:${k}`);
  }
  send(content) {
    window.kernelSend(JSON.stringify(content)).then((text) => {
      const { changes, replies } = JSON.parse(text);
      this.apply(changes);
      for (const r of replies) this.emit("msg:custom", decode(r), []);
    });
  }
}
window.model = new Model();
window.renderView = () => {
  window.t0 = performance.now();
  widget.render({ model: window.model, el: document.getElementById("host") });
};
</script></body></html>"""


def sphere(faces: int, radius: float = 30.0) -> trimesh.Trimesh:
    n = round(np.sqrt(faces / 4))  # a uv sphere of n x n has ~4 n^2 triangles
    mesh = trimesh.creation.uv_sphere(radius=radius, count=[n, n])
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


def _encode(value: Any) -> Any:
    if isinstance(value, (bytes, memoryview)):
        return {"__b64__": base64.b64encode(bytes(value)).decode()}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        return {k: _encode(v) for k, v in value.items()}
    return value


class Bridge:
    """Plays the comm between the page's model and a TabbyWidget in this process."""

    def __init__(self, widget: TabbyWidget) -> None:
        self.widget = widget
        self.sent: dict[str, Any] = {}
        self.replies: list[Any] = []
        self.kernel_ms: list[float] = []
        self.shadow_sent_ms: list[float] = []
        self._t = 0.0
        widget._spawn = lambda job: job()
        send_state = widget.send_state

        def timed_send_state(key: Any = None) -> None:
            # When the comm would send the message with the exact shadows (Jupyter sends
            # each state message as it is made; this bridge sends all of them at the end).
            keys = [key] if isinstance(key, str) else (key or [])
            if "shadows_faces" in keys:
                self.shadow_sent_ms.append(1e3 * (time.perf_counter() - self._t))
            send_state(key)

        widget.send_state = timed_send_state  # type: ignore[method-assign]
        widget.send = lambda content, buffers=None: self.replies.append(content)  # type: ignore[method-assign]

    def changes(self) -> dict[str, Any]:
        out = {}
        for name in self.widget.keys:
            if name.startswith("_") or name in ("layout", "comm", "log", "tabbable", "tooltip"):
                continue
            value = getattr(self.widget, name)
            if self.sent.get(name, object()) != value:
                self.sent[name] = value
                out[name] = _encode(value)
        return out

    def handle(self, text: str) -> str:
        self._t = t = time.perf_counter()
        self.widget._handle_custom_msg(json.loads(text), [])
        self.kernel_ms.append(1e3 * (time.perf_counter() - t))
        replies, self.replies = self.replies, []
        return json.dumps({"changes": self.changes(), "replies": replies})


def open_view(
    browser: Any, widget: TabbyWidget | None, mesh: trimesh.Trimesh
) -> tuple[Any, Bridge | None, float]:
    """The view in a fresh page: of a widget (bridged), or of a bare mesh (no kernel)."""
    page = browser.new_page(viewport={"width": 900, "height": 700})
    page.route(
        f"{ORIGIN}/widget.js", lambda r: r.fulfill(path=BUNDLE, content_type="text/javascript")
    )
    page.route(f"{ORIGIN}/", lambda r: r.fulfill(body=PAGE, content_type="text/html"))
    bridge = Bridge(widget) if widget is not None else None
    if bridge is not None:
        page.expose_function("kernelSend", bridge.handle)
    page.goto(f"{ORIGIN}/")
    page.wait_for_function("window.renderView !== undefined")
    state = (
        bridge.changes()
        if bridge is not None
        else {
            "mesh_vertices": _encode(np.ascontiguousarray(mesh.vertices, "<f4").tobytes()),
            "mesh_faces": _encode(np.ascontiguousarray(mesh.faces, "<u4").tobytes()),
            "height": 480,
        }
    )
    page.evaluate("(c) => window.model.apply(c)", state)
    page.evaluate("window.renderView()")
    page.wait_for_selector('[data-ready="1"]', timeout=300_000)
    first = page.evaluate("performance.now() - window.t0")
    return page, bridge, float(first)


def canvas_centre(page: Any) -> tuple[float, float]:
    box = page.locator('[data-testid="tabby-canvas"]').bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


CAMERA = """(seconds) => new Promise((resolve) => {
  // Moves the camera every frame (small zoom steps through the orbit controls, which
  // redraw everything, as an orbit does) and records when frames are drawn.
  const canvas = document.querySelector('[data-testid="tabby-canvas"]');
  const r = canvas.getBoundingClientRect();
  const frames = [];
  const end = performance.now() + 1000 * seconds;
  let sign = 1;
  const tick = (t) => {
    frames.push(t);
    if (t > end) return resolve(frames);
    sign = -sign;
    canvas.dispatchEvent(new WheelEvent("wheel", { deltaY: 2 * sign, clientX: r.x + r.width / 2,
      clientY: r.y + r.height / 2, bubbles: true, cancelable: true }));
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
})"""
IDLE = """(seconds) => new Promise((resolve) => {
  const frames = [];
  const end = performance.now() + 1000 * seconds;
  const tick = (t) => { frames.push(t); if (t > end) resolve(frames); else requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
})"""


# The baseline: the same triangles drawn by bare WebGL2 (one lambert shader, MSAA like the
# view's) on a canvas of the view's size, every frame, with a new camera angle each time.
BARE = """([seconds, width, height]) => new Promise((resolve) => {
  const model = window.model;
  const dv = (name) => model.get(name);
  const pv = dv("mesh_vertices"), fv = dv("mesh_faces");
  const pos = new Float32Array(pv.buffer, pv.byteOffset, pv.byteLength / 4);
  const idx = new Uint32Array(fv.buffer, fv.byteOffset, fv.byteLength / 4);
  const canvas = document.createElement("canvas");
  canvas.width = width; canvas.height = height;
  document.body.append(canvas);
  const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
  const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
  const prog = gl.createProgram();
  gl.attachShader(prog, sh(gl.VERTEX_SHADER, `#version 300 es
    in vec3 p; uniform float a; out vec3 n;
    void main() { float c = cos(a), s = sin(a); vec3 q = vec3(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
      n = normalize(q); gl_Position = vec4(q.x / 40.0, q.z / 40.0, q.y / 80.0, 1.0); }`));
  gl.attachShader(prog, sh(gl.FRAGMENT_SHADER, `#version 300 es
    precision highp float; in vec3 n; out vec4 o;
    void main() { o = vec4(vec3(0.2 + 0.8 * max(dot(n, normalize(vec3(-1.0, -1.0, 1.0))), 0.0)), 1.0); }`));
  gl.linkProgram(prog); gl.useProgram(prog);
  const b = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, b); gl.bufferData(gl.ARRAY_BUFFER, pos, gl.STATIC_DRAW);
  const e = gl.createBuffer(); gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, e); gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, idx, gl.STATIC_DRAW);
  const loc = gl.getAttribLocation(prog, "p"); gl.enableVertexAttribArray(loc); gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
  const ua = gl.getUniformLocation(prog, "a");
  gl.enable(gl.DEPTH_TEST);
  const frames = []; const end = performance.now() + 1000 * seconds;
  const tick = (t) => {
    frames.push(t);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.uniform1f(ua, t / 1000);
    gl.drawElements(gl.TRIANGLES, idx.length, gl.UNSIGNED_INT, 0);
    if (t > end) { canvas.remove(); resolve(frames); } else requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
})"""


def frame_ms(page: Any, script: str, seconds: float = 2.0) -> float:
    """Median interval between animation frames while `script` runs."""
    frames = page.evaluate(script, seconds)
    return float(statistics.median(np.diff(frames))) if len(frames) > 2 else float("nan")


def dispatch_ms(page: Any, script: str, points: list[tuple[float, float]]) -> float:
    """Mean time of one synchronous pointer event handler (the page's clock is coarse, 0.1
    ms, so the events are timed as one block)."""
    times = page.evaluate(script, points)
    return float(sum(times) / len(times))


HOVER = """(points) => {
  const canvas = document.querySelector('[data-testid="tabby-canvas"]');
  const t = performance.now();
  for (const [x, y] of points) {
    canvas.dispatchEvent(new PointerEvent("pointermove", { clientX: x, clientY: y, bubbles: true }));
  }
  return [performance.now() - t].concat(new Array(points.length - 1).fill(0));
}"""
DRAG = """(points) => {
  const tile = document.querySelector('[data-testid="tabby-element-circle"]');
  const r = tile.getBoundingClientRect();
  tile.dispatchEvent(new PointerEvent("pointerdown", { clientX: r.x + 5, clientY: r.y + 5,
    button: 0, pointerId: 7, bubbles: true }));
  const canvas = document.querySelector('[data-testid="tabby-canvas"]');
  const t = performance.now();
  for (const [x, y] of points) {
    canvas.dispatchEvent(new PointerEvent("pointermove", { clientX: x, clientY: y,
      pointerId: 7, bubbles: true }));
  }
  const out = [performance.now() - t].concat(new Array(points.length - 1).fill(0));
  window.lastDrag = points[points.length - 1];
  return out;
}"""
DROP = """(want) => new Promise((resolve) => {
  const root = document.querySelector('[data-testid="tabby-root"]');
  const [x, y] = window.lastDrag;
  const t = performance.now();
  const done = () => requestAnimationFrame(() => resolve(performance.now() - t));
  const observer = new MutationObserver(() => {
    if (root.dataset.placements === String(want) && root.dataset.previewFaces === "0") {
      observer.disconnect();
      done();
    }
  });
  observer.observe(root, { attributes: true });
  document.dispatchEvent(new PointerEvent("pointerup", { clientX: x, clientY: y, pointerId: 7, bubbles: true }));
})"""


def jitter(x: float, y: float, n: int, r: float = 40.0) -> list[tuple[float, float]]:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return [(float(x + r * np.cos(t)), float(y + r * np.sin(t))) for t in a]


def run(browser: Any, faces: int, interact: bool) -> dict[str, float]:
    mesh = sphere(faces)
    t = time.perf_counter()
    # Only the interaction rows need a kernel (a Design of a 1M-face part takes a minute
    # and gigabytes to set up); drawing and hovering need only the mesh.
    widget = TabbyWidget(tw.Design(tw.Surface(mesh))) if interact else None
    setup = time.perf_counter() - t if interact else float("nan")
    page, bridge, first = open_view(browser, widget, mesh)
    row = {"faces": float(len(mesh.faces)), "kernel setup s": setup, "first frame ms": first}
    # Long enough for a few frames even where one takes a second (1M faces, software GL).
    seconds = 2.0 if faces <= 200_000 else 10.0
    row["idle frame ms"] = frame_ms(page, IDLE, seconds)
    row["camera frame ms"] = frame_ms(page, CAMERA, seconds)
    box = page.locator('[data-testid="tabby-canvas"]').bounding_box()
    bare = page.evaluate(BARE, [seconds, int(box["width"]), int(box["height"])])
    row["bare WebGL ms"] = float(statistics.median(np.diff(bare)))
    row["camera / bare"] = row["camera frame ms"] / row["bare WebGL ms"]
    x, y = canvas_centre(page)
    row["hover ms"] = dispatch_ms(page, HOVER, jitter(x, y, 40))
    assert page.locator('[data-hover="1"]').count() == 1, "the hover rays missed the part"
    if bridge is not None:
        # The first drop also infers the region (computed once per surface): not timed.
        dispatch_ms(page, DRAG, jitter(x, y, 4, r=60.0))
        page.evaluate(DROP, 1)
        row["drag shadow ms"] = dispatch_ms(page, DRAG, jitter(x, y, 40))
        n, m = len(bridge.kernel_ms), len(bridge.shadow_sent_ms)
        total = float(page.evaluate(DROP, 2))
        kernel = bridge.kernel_ms[n]
        row["kernel: shadows sent ms"] = bridge.shadow_sent_ms[m]
        row["kernel: all sent ms"] = kernel
        row["browser + bridge ms"] = total - kernel
        # Over Jupyter's comm the shadows' message leaves when it is made: the round trip is
        # that, plus the browser's part (the bridge's CDP transfer included, an upper bound).
        row["drop -> exact ms"] = row["kernel: shadows sent ms"] + row["browser + bridge ms"]
        assert len(bridge.widget.design.placements) == 2, "the drops did not place"
    page.close()
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 1M-face mesh")
    parser.add_argument("--smoke", action="store_true", help="one ~20k-face mesh (seconds)")
    args = parser.parse_args()
    if not BUNDLE.is_file():
        raise SystemExit(f"{BUNDLE} is missing: run `cd js && npm run build`")
    from playwright.sync_api import sync_playwright

    sizes = [(20_000, True)] if args.smoke else [(100_000, True)]
    if not (args.smoke or args.quick):
        sizes.append((1_000_000, False))
    print("headless Chromium, software GL (SwiftShader): CPU rendering, times are upper bounds")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
        try:
            rows = [run(browser, faces, interact) for faces, interact in sizes]
        finally:
            browser.close()
    keys = list(dict.fromkeys(k for r in rows for k in r))
    print("  ".join(f"{k:>16}" for k in keys))
    for r in rows:
        print("  ".join(f"{r.get(k, float('nan')):>16.1f}" for k in keys))
    targets = {"hover ms": 2.0, "drag shadow ms": 16.0, "drop -> exact ms": 100.0}
    for r in rows:
        for k, target in targets.items():
            if k in r:
                print(
                    f"{int(r['faces']):>9} faces  {k:<16} {r[k]:8.1f}  = {r[k] / target:5.2f} x target {target:g}"
                )


if __name__ == "__main__":
    main()
