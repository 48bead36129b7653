// One view of a TabbyWidget: reads the traits the kernel publishes and draws them; turns
// gestures (tools.ts), panel edits (panel.ts) and buttons into intents (kernel.ts).
//
// Data flows one way: the view never changes the design itself. Hovering and dragging are
// the only things it does on its own (the cursor dot, the candidate region, the bent
// drag shadow); the kernel's state replaces them as soon as it arrives.

import { DecodeError, decodeTriangles, type TriangleArrays } from "./buffers";
import { element, STYLE, saveBytes, takeFocus } from "./dom";
import { shadedSurface, shadowGroups } from "./geometry";
import { type Invoke, invokeOver, Kernel } from "./kernel";
import type { KeyAction } from "./keys";
import { type AnyModel, type Handler, type Part, TRAIT_PARTS, TRAITS } from "./model";
import { SurfacePaint } from "./paint";
import {
  type PaletteEntry,
  PaletteView,
  parsePalette,
  parseShapes,
  type ShapeData,
} from "./palette";
import { Panel } from "./panel";
import type { Hit } from "./picking";
import * as P from "./protocol";
import { decodeLabels, decodeMask } from "./regions";
import { Scene3D } from "./scene";
import { Chrome } from "./toolbar";
import { Tools } from "./tools";

const CREASE_DEG = 40;

function num(model: AnyModel, name: string, fallback: number): number {
  const v = model.get(name);
  return typeof v === "number" && Number.isFinite(v) ? v : fallback;
}
function str(model: AnyModel, name: string): string {
  const v = model.get(name);
  return typeof v === "string" ? v : "";
}

export class TabbyView {
  readonly root: HTMLDivElement;
  readonly stage: HTMLDivElement;
  readonly scene: Scene3D;
  private readonly chrome = new Chrome();
  private readonly events = new AbortController();
  private readonly modelHandlers: Array<[string, Handler]> = [];
  private readonly kernel: Kernel;
  private readonly tools: Tools;
  private readonly panel: Panel;
  private readonly palette: PaletteView;
  private placements: P.PlacementSummary[] = [];
  private suggestions: P.SuggestionSummary[] = [];
  private shapes: ShapeData[] = [];
  private entries: PaletteEntry[] = [];
  private readonly paint: SurfacePaint;
  private localError = "";
  private dirty = new Set<Part>([
    "mesh",
    "colors",
    "shadows",
    "suggestion",
    "shapes",
    "solid",
    "status",
  ]);
  private syncQueued = false;
  private disposed = false;

  constructor(
    private readonly model: AnyModel,
    host: HTMLElement,
    invoke: Invoke,
  ) {
    const signal = this.events.signal;
    this.root = element("div", {
      class: "tabby",
      tabindex: "0",
      "data-testid": "tabby-root",
      "data-ready": "0",
      "data-hover": "0",
      // Keeps JupyterLab's notebook shortcuts (D D, Z, ...) from firing while the view has
      // focus; the view's own keys are handled by the tools.
      "data-lm-suppress-shortcuts": "true",
      "aria-label": "3D texture design view",
    });
    this.stage = element("div", { class: "tabby-stage" });
    this.scene = new Scene3D(this.stage);
    this.paint = new SurfacePaint(this.scene);
    this.kernel = new Kernel(invoke, invokeOver(model), () => this.mark("status"));
    this.tools = new Tools(this, signal);
    this.palette = new PaletteView(
      (name, e) => this.tools.pressPalette(name, e),
      (name) => this.choose(name),
      signal,
    );
    this.panel = new Panel(
      {
        previewSelection: (r, s) => this.tools.previewSelection(r, s),
        commitSelection: (change) => {
          const p = this.selected();
          if (!p) return;
          this.tools.expectKernel();
          this.send(P.moveIntent(p.id, change), () => this.tools.clearPreview());
        },
        commitPattern: (changes) => this.send(P.patternIntent(changes)),
        grow: (rings) => this.send(P.growIntent(rings)),
        texture: (kind, amount, target) => this.send(P.textureIntent(kind, amount, target)),
      },
      signal,
    );
    const body = element("div", { class: "tabby-body" });
    body.append(this.palette.root, this.stage, this.panel.root);
    const c = this.chrome;
    this.root.append(
      element("style", {}, STYLE),
      c.banner,
      c.toolbar,
      c.suggestBar,
      body,
      c.status,
    );
    host.append(this.root);
    this.wire(signal);
    const error = this.scene.start(signal);
    if (error) this.localError = error;
    this.scene.beforeDraw = () => this.tools.placeHandles();
    this.scene.onContextLost = (lost) =>
      this.notify(
        lost
          ? "the 3D view lost its WebGL context; it will redraw when the browser restores it"
          : "",
      );
    this.scene.afterDraw = () => {
      if (this.scene.triangles > 0) this.root.dataset.ready = "1";
    };
    this.resize();
    this.scheduleSync();
  }

  // ------------------------------------------------------------------ wiring

  private wire(signal: AbortSignal): void {
    const on = (event: string, handler: Handler): void => {
      this.model.on(event, handler);
      this.modelHandlers.push([event, handler]);
    };
    for (const [key, name] of Object.entries(TRAITS)) {
      const part = TRAIT_PARTS[key as keyof typeof TRAITS] ?? "status";
      if (key !== "height") on(`change:${name}`, () => this.mark(part));
    }
    on(`change:${TRAITS.height}`, () => this.resize());
    const c = this.chrome;
    const click = (b: HTMLElement, fn: () => void) => b.addEventListener("click", fn, { signal });
    click(c.undo, () => this.send(P.undoIntent()));
    click(c.redo, () => this.send(P.redoIntent()));
    click(c.remove, () => this.keyAction("remove", false));
    click(c.region, () => this.tools.setMode(this.tools.regionMode ? null : "region"));
    click(c.line, () => this.tools.setMode(this.tools.lineMode ? null : "line"));
    click(c.accept, () => this.keyAction("accept", false));
    click(c.reject, () => this.keyAction("reject", false));
    click(c.previous, () => this.keyAction("previous", false));
    click(c.next, () => this.keyAction("next", false));
    click(c.build, () => this.send(P.buildIntent()));
    click(c.cancel, () => this.send(P.cancelIntent()));
    click(c.solid, () => this.showSolid(!this.scene.solidShown));
    click(c.stl, () => this.send(P.downloadIntent("stl")));
    click(c.threemf, () => this.send(P.downloadIntent("3mf")));
    takeFocus(this.root, this.stage, signal);
  }

  private mark(part: Part): void {
    this.dirty.add(part);
    this.scheduleSync();
  }

  private scheduleSync(): void {
    if (this.syncQueued) return;
    this.syncQueued = true;
    // The kernel sends related traits together: apply them once per batch.
    queueMicrotask(() => {
      this.syncQueued = false;
      if (!this.disposed) this.sync();
    });
  }

  private decode(name: string, vertices: string, faces: string): TriangleArrays | null {
    try {
      const mesh = decodeTriangles(this.model.get(vertices), this.model.get(faces), name);
      if (this.localError.startsWith(name)) this.localError = "";
      return mesh;
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
      return null;
    }
  }

  private sync(): void {
    const d = this.dirty;
    if (d.has("mesh")) {
      const mesh = this.decode("surface", TRAITS.meshVertices, TRAITS.meshFaces);
      if (mesh)
        this.scene.setSurface(
          shadedSurface(mesh.positions, mesh.indices, CREASE_DEG),
          mesh.positions,
        );
      d.add("colors");
    }
    if (d.has("colors")) this.updateColors();
    if (d.has("shapes")) {
      this.shapes = parseShapes(this.model.get(TRAITS.shapes));
      this.entries = parsePalette(this.model.get(TRAITS.palette), this.shapes.length);
      this.palette.update(this.entries, this.shapes, str(this.model, TRAITS.element));
    }
    if (d.has("suggestion")) {
      this.suggestions = P.parseSuggestions(this.model.get(TRAITS.suggestions));
      const mesh = this.decode("suggestion", TRAITS.suggestionVertices, TRAITS.suggestionFaces);
      this.scene.setSuggestion(mesh);
      this.root.dataset.suggestionFaces = String(mesh ? mesh.indices.length / 3 : 0);
    }
    if (d.has("shadows")) {
      this.placements = P.parsePlacements(this.model.get(TRAITS.placements));
      const mesh = this.decode("shadows", TRAITS.shadowsVertices, TRAITS.shadowsFaces);
      const chosen = this.selected();
      this.tools.kernelDrew();
      this.scene.setShadows(
        mesh,
        shadowGroups(mesh ? mesh.indices.length / 3 : 0, chosen ? chosen.shadow : null),
      );
    }
    if (d.has("solid")) {
      const solid = this.model.get(TRAITS.solid) as { vertices?: unknown; faces?: unknown } | null;
      let mesh: TriangleArrays | null = null;
      try {
        mesh = decodeTriangles(solid?.vertices, solid?.faces, "solid");
      } catch (err) {
        if (!(err instanceof DecodeError)) throw err;
        this.localError = err.message;
      }
      const faces = mesh ? mesh.indices.length / 3 : 0;
      this.scene.setSolid(faces > 0 ? mesh : null);
      this.root.dataset.solidFaces = String(faces);
      this.showSolid(faces > 0);
    }
    d.clear();
    this.updateStatus();
    this.scene.requestRender();
  }

  private updateColors(): void {
    const n = this.scene.triangles;
    try {
      const labels = decodeLabels(this.model.get(TRAITS.segmentLabels), n);
      this.paint.setData(decodeMask(this.model.get(TRAITS.regionMask), n), labels);
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
      this.paint.setData(null, null);
    }
    this.root.dataset.regionFaces = String(this.paint.regionFaces);
  }

  // ------------------------------------------------------------------ ToolHost

  selected(): P.PlacementSummary | null {
    const id = num(this.model, TRAITS.selected, -1);
    return this.placements.find((p) => p.id === id) ?? null;
  }

  shapeOf(p: P.PlacementSummary): ShapeData | null {
    return this.shapes[p.shape] ?? null;
  }

  paletteShape(name: string): ShapeData | null {
    const entry = this.entries.find((e) => e.name === name);
    return entry ? (this.shapes[entry.shape] ?? null) : null;
  }

  hover(hit: Hit | null): void {
    const cursor = this.scene.cursor;
    cursor.visible = hit !== null;
    this.root.dataset.hover = hit ? "1" : "0";
    if (hit) {
      cursor.position.set(...hit.point);
      const s = cursor.scale.x * 0.5;
      cursor.position.x += hit.normal[0] * s;
      cursor.position.y += hit.normal[1] * s;
      cursor.position.z += hit.normal[2] * s;
    }
    this.paint.hover(hit ? hit.face : -1);
    const label = this.paint.hovered;
    this.root.dataset.hoverLabel = label === null ? "" : String(label);
    this.scene.requestRender();
  }

  tint(hit: Hit | null): void {
    this.scene.cursor.visible = false;
    this.root.dataset.tintFaces = String(this.paint.tint(hit ? hit.face : null));
  }

  choose(name: string): void {
    this.send(P.chooseIntent(name));
  }

  keyContext(): { selection: boolean; suggestion: boolean } {
    return { selection: this.selected() !== null, suggestion: this.shownSuggestion() >= 0 };
  }

  keyAction(action: KeyAction, repeat: boolean): void {
    // Holding a key repeats undo, redo and cycling, never a one-off action.
    if (repeat && !["undo", "redo", "previous", "next"].includes(action)) return;
    const shown = this.shownSuggestion();
    const sel = this.selected();
    if (action === "undo") this.send(P.undoIntent());
    else if (action === "redo") this.send(P.redoIntent());
    else if (action === "remove" && sel) this.send(P.removeIntent(sel.id));
    else if (action === "deselect") this.send(P.selectIntent(null));
    else if (action === "accept" && shown >= 0) this.send(P.acceptIntent(shown));
    else if (action === "reject" && shown >= 0) this.send(P.rejectIntent());
    else if ((action === "previous" || action === "next") && this.suggestions.length > 1) {
      this.send(P.cycleIntent(action === "previous" ? -1 : 1));
    }
  }

  modesChanged(): void {
    this.chrome.line.setAttribute("aria-pressed", String(this.tools.lineMode));
    this.chrome.region.setAttribute("aria-pressed", String(this.tools.regionMode));
  }

  notify(message: string): void {
    this.localError = message;
    this.updateStatus();
  }

  send(intent: P.Intent, then?: () => void): void {
    void this.kernel.call(intent).then(({ reply, buffers }) => {
      if (this.disposed) return;
      if (reply.type === "error") this.localError = reply.message;
      else if (this.localError && !this.localError.startsWith("WebGL")) this.localError = "";
      if (reply.type === "ack" && intent.type === "download") this.save(reply, buffers);
      then?.();
      this.updateStatus();
    });
  }

  /** Saves a download's bytes through a Blob link (the browser's own download). */
  private save(reply: P.Reply, buffers: DataView[]): void {
    const data = buffers[0];
    if (!data) {
      this.notify("the kernel sent no file");
      return;
    }
    const name = reply.filename ?? "tabby-solid";
    saveBytes(this.root, data, name, reply.mime ?? "application/octet-stream");
    this.root.dataset.downloaded = `${name}:${data.byteLength}`;
  }

  private showSolid(on: boolean): void {
    const have = Number(this.root.dataset.solidFaces ?? 0) > 0;
    this.scene.showSolid(on && have);
    this.chrome.showingSolid(on && have);
    this.root.dataset.showing = on && have ? "solid" : "design";
  }

  private shownSuggestion(): number {
    const i = num(this.model, TRAITS.suggestionIndex, -1);
    return Number.isInteger(i) && i >= 0 && i < this.suggestions.length ? i : -1;
  }

  private updateStatus(): void {
    const sel = this.selected();
    const pattern = P.parsePattern(this.model.get(TRAITS.pattern));
    const shown = this.shownSuggestion();
    const ds = this.root.dataset;
    this.chrome.render({
      placements: this.placements.length,
      selected: sel ? sel.id : -1,
      operations: num(this.model, TRAITS.logLength, 0),
      pending: this.kernel.pending,
      busy: str(this.model, TRAITS.busy),
      error: str(this.model, TRAITS.error) || this.localError,
      pattern,
      solidInfo: str(this.model, TRAITS.solidInfo),
      haveSolid: Number(ds.solidFaces ?? 0) > 0,
      canUndo: this.model.get(TRAITS.canUndo) === true,
      canRedo: this.model.get(TRAITS.canRedo) === true,
      suggestions: this.suggestions,
      shown,
    });
    ds.placements = String(this.placements.length);
    ds.selected = String(sel ? sel.id : -1);
    ds.suggestions = String(this.suggestions.length);
    ds.suggestion = String(shown);
    ds.pending = String(this.kernel.pending);
    ds.busy = str(this.model, TRAITS.busy) ? "1" : "0";
    this.panel.update({
      selected: sel,
      pattern,
      texture: P.parseTexture(this.model.get(TRAITS.texture)),
      elements: this.palette.names,
      regionFaces: this.paint.regionFaces,
    });
  }

  private resize(): void {
    const height = Math.max(120, Math.round(num(this.model, TRAITS.height, 480)));
    this.stage.style.height = `${height}px`;
    this.scene.requestRender();
  }

  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    this.events.abort();
    this.kernel.dispose();
    for (const [event, handler] of this.modelHandlers) this.model.off(event, handler);
    this.scene.dispose();
    this.root.remove();
  }
}
