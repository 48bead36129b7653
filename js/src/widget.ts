// The 3D view of a tabby_widget Design, as an anywidget module.
//
// Data flows one way. The kernel publishes the design as traits (the surface mesh, the
// placements' shadows and summaries, the selection, the last error); the view draws them.
// A gesture (click, key, button) becomes one intent message to the kernel, which turns it
// into one Design operation and publishes the new state. The view never changes the
// design itself; hovering is the only thing it does on its own (a cursor dot and the
// candidate region under it, no kernel round trip). Which suggested pattern is shown is
// view state, but the kernel keeps it too (`cycle` intents), so that every view of one
// widget, and Python, agree on what Tab accepts.

import {
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  HemisphereLight,
  type Intersection,
  Mesh,
  MeshBasicMaterial,
  MeshStandardMaterial,
  PerspectiveCamera,
  Raycaster,
  Scene,
  SphereGeometry,
  Vector2,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { acceleratedRaycast, computeBoundsTree, disposeBoundsTree } from "three-mesh-bvh";
import { DecodeError, decodeTriangles } from "./buffers";
import { frameSphere, VIEW_DIRECTION } from "./framing";
import {
  type Bounds,
  boundingSphere,
  creasedTriangles,
  SELECTED_MATERIAL,
  SHADOW_MATERIAL,
  shadowGroups,
  triangleOfVertex,
} from "./geometry";
import { keyAction } from "./keys";
import { type AnyModel, type Handler, TRAITS } from "./model";
import { isClick, type PointerDown, toNdc } from "./pointer";
import {
  acceptIntent,
  cycleIntent,
  type Intent,
  type PlacementSummary,
  parsePlacements,
  parseReply,
  parseSuggestions,
  pickIntent,
  redoIntent,
  regionIntent,
  rejectIntent,
  removeIntent,
  type SuggestionSummary,
  selectIntent,
  undoIntent,
} from "./protocol";
import {
  decodeLabels,
  decodeMask,
  type FacePalette,
  type FaceState,
  facesByLabel,
  labelAt,
  paintFaces,
  type Rgb,
} from "./regions";
import { statusText, suggestionText } from "./status";

// three-mesh-bvh's documented extension of BufferGeometry. three.js is bundled into this
// module, so this touches only the view's own copy of it.
BufferGeometry.prototype.computeBoundsTree = computeBoundsTree;
BufferGeometry.prototype.disposeBoundsTree = disposeBoundsTree;

const FOV = 35;
const CREASE_DEG = 40;
const COLORS = {
  surface: 0xc9ced6,
  shadow: 0x2b7bd6,
  selected: 0xf08c00,
  suggestion: 0x2bb673,
  region: 0xa6cff2,
  hover: 0xdcedfc,
  hoverRegion: 0xc4e1f8,
  cursor: 0xe03a3e,
  sky: 0xffffff,
  ground: 0x5a5f66,
} as const;

function rgb(hex: number): Rgb {
  // Color converts from sRGB to the linear space vertex colours are blended in.
  const c = new Color(hex);
  return [c.r, c.g, c.b];
}

const PALETTE: FacePalette = {
  base: rgb(COLORS.surface),
  region: rgb(COLORS.region),
  hover: rgb(COLORS.hover),
  hoverRegion: rgb(COLORS.hoverRegion),
};

const STYLE = `
.tabby { position: relative; outline: none; font-family: var(--jp-ui-font-family, system-ui, sans-serif);
  font-size: var(--jp-ui-font-size1, 13px); color: var(--jp-ui-font-color1, #222);
  border: 1px solid var(--jp-border-color2, #ddd); border-radius: 4px; overflow: hidden; }
.tabby:focus-visible { box-shadow: 0 0 0 2px var(--jp-brand-color1, #1976d2); }
.tabby-toolbar { display: flex; align-items: center; gap: 6px; padding: 4px 6px;
  background: var(--jp-layout-color1, #fff); border-bottom: 1px solid var(--jp-border-color2, #ddd); }
.tabby-toolbar button { font: inherit; padding: 2px 10px; cursor: pointer; border-radius: 3px;
  color: var(--jp-ui-font-color1, #222); background: var(--jp-layout-color2, #eee);
  border: 1px solid var(--jp-border-color1, #bbb); }
.tabby-toolbar button:disabled { opacity: 0.45; cursor: default; }
.tabby-toolbar button[aria-pressed="true"] { background: var(--jp-brand-color3, #bbdefb);
  border-color: var(--jp-brand-color1, #1976d2); }
.tabby-suggest { border-bottom: 1px solid var(--jp-border-color2, #ddd); }
.tabby-suggestion { flex: 1; min-width: 0; overflow: hidden; text-overflow: ellipsis; white-space: pre; }
.tabby-stage.tabby-region-mode canvas { cursor: crosshair; }
.tabby-status { flex: 1; min-width: 0; display: flex; gap: 12px; overflow: hidden; white-space: nowrap; }
.tabby-counts { color: var(--jp-ui-font-color2, #555); }
.tabby-error { color: var(--jp-error-color1, #d32f2f); overflow: hidden; text-overflow: ellipsis; }
.tabby-stage { position: relative; overflow: hidden; background: var(--jp-layout-color2, #eef0f3); }
.tabby-stage canvas { display: block; touch-action: none; }
`;

function numberTrait(model: AnyModel, name: string, fallback: number): number {
  const v = model.get(name);
  return typeof v === "number" && Number.isFinite(v) ? v : fallback;
}

function stringTrait(model: AnyModel, name: string): string {
  const v = model.get(name);
  return typeof v === "string" ? v : "";
}

function element<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Record<string, string>,
  text?: string,
): HTMLElementTagNameMap[K] {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  return node;
}

class TabbyView {
  private readonly model: AnyModel;
  private readonly root: HTMLDivElement;
  private readonly stage: HTMLDivElement;
  private readonly counts: HTMLSpanElement;
  private readonly errorLine: HTMLSpanElement;
  private readonly undoButton: HTMLButtonElement;
  private readonly redoButton: HTMLButtonElement;
  private readonly deleteButton: HTMLButtonElement;
  private readonly regionButton: HTMLButtonElement;
  private readonly acceptButton: HTMLButtonElement;
  private readonly rejectButton: HTMLButtonElement;
  private readonly previousButton: HTMLButtonElement;
  private readonly nextButton: HTMLButtonElement;
  private readonly suggestionLine: HTMLSpanElement;

  private readonly events = new AbortController();
  private readonly modelHandlers: Array<[string, Handler]> = [];
  private readonly pending = new Map<string, Intent["type"]>();

  private renderer: WebGLRenderer | null = null;
  private controls: OrbitControls | null = null;
  private resizeObserver: ResizeObserver | null = null;
  private readonly scene = new Scene();
  private readonly camera = new PerspectiveCamera(FOV, 1, 0.1, 1000);
  private readonly raycaster = new Raycaster();
  private readonly surface: Mesh<BufferGeometry, MeshStandardMaterial>;
  private readonly shadows: Mesh<BufferGeometry, MeshStandardMaterial[]>;
  private readonly cursor: Mesh<SphereGeometry, MeshBasicMaterial>;
  private readonly suggestion: Mesh<BufferGeometry, MeshStandardMaterial>;

  private bounds: Bounds | null = null;
  private triangles = 0;
  private placements: PlacementSummary[] = [];
  private suggestions: SuggestionSummary[] = [];
  /** Per-face colouring: the region, the candidate labels and the one under the cursor. */
  private faces: FaceState = { mask: null, labels: null, hover: null };
  private labelFaces = new Map<number, Uint32Array>();
  private colors: BufferAttribute | null = null;
  private regionMode = false;
  private localError = "";
  private frame = 0;
  private hover: { x: number; y: number } | null = null;
  private down: PointerDown | null = null;
  private dirty = { mesh: true, shadows: true, colors: true, suggestion: true, status: true };
  private syncQueued = false;
  private needsFraming = false;
  private disposed = false;

  constructor(model: AnyModel, host: HTMLElement) {
    this.model = model;
    this.root = element("div", {
      class: "tabby",
      tabindex: "0",
      "data-testid": "tabby-root",
      "data-ready": "0",
      "data-hover": "0",
      // Keeps JupyterLab's notebook shortcuts (D D, Z, ...) from firing while the view
      // has focus; the view's own keys are handled below.
      "data-lm-suppress-shortcuts": "true",
      "aria-label": "3D texture design view",
    });
    const style = element("style", {}, STYLE);
    const toolbar = element("div", { class: "tabby-toolbar", role: "toolbar" });
    this.undoButton = element(
      "button",
      { type: "button", "data-testid": "tabby-undo", title: "Undo (Ctrl/Cmd+Z)" },
      "Undo",
    );
    this.redoButton = element(
      "button",
      { type: "button", "data-testid": "tabby-redo", title: "Redo (Shift+Ctrl/Cmd+Z)" },
      "Redo",
    );
    this.deleteButton = element(
      "button",
      {
        type: "button",
        "data-testid": "tabby-delete",
        title: "Delete the selected placement (Delete)",
      },
      "Delete selected",
    );
    const status = element("div", { class: "tabby-status", "data-testid": "tabby-status" });
    this.counts = element("span", {
      class: "tabby-counts",
      role: "status",
      "data-testid": "tabby-counts",
    });
    this.errorLine = element("span", {
      class: "tabby-error",
      role: "alert",
      "data-testid": "tabby-error",
    });
    status.append(this.counts, this.errorLine);
    this.regionButton = element(
      "button",
      {
        type: "button",
        "data-testid": "tabby-region",
        "aria-pressed": "false",
        title:
          "Then click the surface: the candidate region there becomes the region (or Alt+click)",
      },
      "Region",
    );
    toolbar.append(this.undoButton, this.redoButton, this.deleteButton, this.regionButton, status);

    // The suggestion line: always there (so the canvas does not move when suggestions
    // come and go), with buttons for hosts that keep Tab, Escape or brackets for themselves.
    const suggest = element("div", {
      class: "tabby-toolbar tabby-suggest",
      role: "toolbar",
      "aria-label": "suggested pattern",
    });
    this.acceptButton = element(
      "button",
      { type: "button", "data-testid": "tabby-accept", title: "Accept the pattern shown (Tab)" },
      "Accept",
    );
    this.rejectButton = element(
      "button",
      { type: "button", "data-testid": "tabby-reject", title: "Reject the suggestions (Esc)" },
      "Reject",
    );
    this.previousButton = element(
      "button",
      {
        type: "button",
        "data-testid": "tabby-previous",
        title: "Previous suggestion ([)",
        "aria-label": "previous suggestion",
      },
      "◀",
    );
    this.nextButton = element(
      "button",
      {
        type: "button",
        "data-testid": "tabby-next",
        title: "Next suggestion (])",
        "aria-label": "next suggestion",
      },
      "▶",
    );
    this.suggestionLine = element("span", {
      class: "tabby-suggestion",
      role: "status",
      "data-testid": "tabby-suggestion",
    });
    suggest.append(
      this.acceptButton,
      this.rejectButton,
      this.previousButton,
      this.nextButton,
      this.suggestionLine,
    );
    this.stage = element("div", { class: "tabby-stage" });
    this.root.append(style, toolbar, suggest, this.stage);
    host.append(this.root);

    this.surface = new Mesh(
      new BufferGeometry(),
      // White times the per-face colour attribute (the region, the hovered candidate).
      new MeshStandardMaterial({
        color: 0xffffff,
        vertexColors: true,
        roughness: 0.65,
        metalness: 0.05,
      }),
    );
    this.surface.raycast = acceleratedRaycast;
    const shadowMaterials: MeshStandardMaterial[] = [];
    shadowMaterials[SHADOW_MATERIAL] = new MeshStandardMaterial({
      color: COLORS.shadow,
      roughness: 0.5,
      polygonOffset: true,
      polygonOffsetFactor: -2,
      polygonOffsetUnits: -2,
    });
    shadowMaterials[SELECTED_MATERIAL] = new MeshStandardMaterial({
      color: COLORS.selected,
      emissive: new Color(COLORS.selected).multiplyScalar(0.35),
      roughness: 0.45,
      polygonOffset: true,
      polygonOffsetFactor: -3,
      polygonOffsetUnits: -3,
    });
    this.shadows = new Mesh(new BufferGeometry(), shadowMaterials);
    this.shadows.renderOrder = 1;
    this.cursor = new Mesh(
      new SphereGeometry(1, 16, 12),
      new MeshBasicMaterial({ color: COLORS.cursor }),
    );
    this.cursor.visible = false;
    this.cursor.renderOrder = 3;
    // The suggestion shown: translucent, and a colour of its own, over the placed shadows.
    this.suggestion = new Mesh(
      new BufferGeometry(),
      new MeshStandardMaterial({
        color: COLORS.suggestion,
        emissive: new Color(COLORS.suggestion).multiplyScalar(0.25),
        roughness: 0.5,
        transparent: true,
        opacity: 0.55,
        depthWrite: false,
        polygonOffset: true,
        polygonOffsetFactor: -4,
        polygonOffsetUnits: -4,
      }),
    );
    this.suggestion.renderOrder = 2;
    this.raycaster.firstHitOnly = true;

    this.camera.up.set(0, 0, 1);
    // Lights ride with the camera (key from the upper left, fill from the right), so every
    // side of the part reads well whichever way it is turned; the sky light is world z-up.
    const key = new DirectionalLight(0xffffff, 2.2);
    key.position.set(-1, 1.2, 1);
    const fill = new DirectionalLight(0xffffff, 0.6);
    fill.position.set(1.2, -0.3, 0.6);
    for (const light of [key, fill]) {
      light.target.position.set(0, 0, -1);
      this.camera.add(light, light.target);
    }
    const sky = new HemisphereLight(COLORS.sky, COLORS.ground, 1.0);
    sky.position.set(0, 0, 1);
    this.scene.add(sky, this.camera, this.surface, this.shadows, this.suggestion, this.cursor);

    this.listenToModel();
    this.listenToToolbar();
    this.startRenderer();
    this.scheduleSync();
  }

  // ------------------------------------------------------------------ setup

  private startRenderer(): void {
    let renderer: WebGLRenderer;
    try {
      // preserveDrawingBuffer: the view renders on demand, so the last frame must stay on
      // the canvas (for "save image", screenshots and tests reading pixels).
      renderer = new WebGLRenderer({ antialias: true, alpha: true, preserveDrawingBuffer: true });
    } catch (err) {
      this.localError = `WebGL is not available here, so the 3D view cannot be drawn (${String(err)})`;
      this.dirty.status = true;
      return;
    }
    this.renderer = renderer;
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setClearColor(0x000000, 0);
    const canvas = renderer.domElement;
    canvas.setAttribute("data-testid", "tabby-canvas");
    this.stage.append(canvas);

    const controls = new OrbitControls(this.camera, canvas);
    controls.enableDamping = true;
    controls.dampingFactor = 0.12;
    controls.addEventListener("change", () => this.requestRender());
    this.controls = controls;

    const signal = this.events.signal;
    canvas.addEventListener("pointerdown", (e) => this.onPointerDown(e), { signal });
    canvas.addEventListener("pointerup", (e) => this.onPointerUp(e), { signal });
    canvas.addEventListener("pointermove", (e) => this.onPointerMove(e), { signal });
    canvas.addEventListener("pointerleave", () => this.onPointerLeave(), { signal });
    // Right-drag pans the camera: keep JupyterLab's context menu out of the way.
    canvas.addEventListener(
      "contextmenu",
      (e) => {
        e.preventDefault();
        e.stopPropagation();
      },
      { signal },
    );
    canvas.addEventListener(
      "webglcontextlost",
      (e) => {
        e.preventDefault();
        this.localError =
          "the 3D view lost its WebGL context; it will redraw when the browser restores it";
        this.updateStatus();
      },
      { signal },
    );
    canvas.addEventListener(
      "webglcontextrestored",
      () => {
        this.localError = "";
        this.updateStatus();
        this.requestRender();
      },
      { signal },
    );

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(this.stage);
    this.resize();
  }

  private listenToModel(): void {
    const on = (event: string, handler: Handler): void => {
      this.model.on(event, handler);
      this.modelHandlers.push([event, handler]);
    };
    const mesh = (): void => {
      this.dirty.mesh = true;
      this.scheduleSync();
    };
    const shadows = (): void => {
      this.dirty.shadows = true;
      this.scheduleSync();
    };
    const status = (): void => {
      this.dirty.status = true;
      this.scheduleSync();
    };
    const colors = (): void => {
      this.dirty.colors = true;
      this.scheduleSync();
    };
    const suggestion = (): void => {
      this.dirty.suggestion = true;
      this.scheduleSync();
    };
    on(`change:${TRAITS.meshVertices}`, mesh);
    on(`change:${TRAITS.meshFaces}`, mesh);
    on(`change:${TRAITS.shadowsVertices}`, shadows);
    on(`change:${TRAITS.shadowsFaces}`, shadows);
    on(`change:${TRAITS.placements}`, shadows);
    on(`change:${TRAITS.selected}`, shadows);
    on(`change:${TRAITS.error}`, status);
    on(`change:${TRAITS.logLength}`, status);
    on(`change:${TRAITS.canUndo}`, status);
    on(`change:${TRAITS.canRedo}`, status);
    on(`change:${TRAITS.segmentLabels}`, colors);
    on(`change:${TRAITS.regionMask}`, colors);
    on(`change:${TRAITS.suggestionVertices}`, suggestion);
    on(`change:${TRAITS.suggestionFaces}`, suggestion);
    on(`change:${TRAITS.suggestions}`, suggestion);
    on(`change:${TRAITS.suggestionIndex}`, suggestion);
    on(`change:${TRAITS.height}`, () => this.resize());
    on("msg:custom", (msg) => this.onReply(msg));
  }

  private listenToToolbar(): void {
    const signal = this.events.signal;
    this.undoButton.addEventListener("click", () => this.send(undoIntent()), { signal });
    this.redoButton.addEventListener("click", () => this.send(redoIntent()), { signal });
    this.deleteButton.addEventListener("click", () => this.removeSelected(), { signal });
    this.regionButton.addEventListener("click", () => this.setRegionMode(!this.regionMode), {
      signal,
    });
    this.acceptButton.addEventListener("click", () => this.acceptShown(), { signal });
    this.rejectButton.addEventListener("click", () => this.rejectShown(), { signal });
    this.previousButton.addEventListener("click", () => this.cycle(-1), { signal });
    this.nextButton.addEventListener("click", () => this.cycle(1), { signal });
    this.root.addEventListener("keydown", (e) => this.onKeyDown(e), { signal });
  }

  // ------------------------------------------------------------------ state -> view

  /** Applies trait changes once per batch (the kernel sends related traits together). */
  private scheduleSync(): void {
    if (this.syncQueued) return;
    this.syncQueued = true;
    queueMicrotask(() => {
      this.syncQueued = false;
      if (!this.disposed) this.sync();
    });
  }

  private sync(): void {
    if (this.dirty.mesh) {
      this.dirty.mesh = false;
      this.updateSurface();
      this.dirty.colors = true;
      this.dirty.status = true;
    }
    if (this.dirty.colors) {
      this.dirty.colors = false;
      this.updateColors();
      this.dirty.status = true;
    }
    if (this.dirty.suggestion) {
      this.dirty.suggestion = false;
      this.updateSuggestion();
      this.dirty.status = true;
    }
    if (this.dirty.shadows) {
      this.dirty.shadows = false;
      this.updateShadows();
      this.dirty.status = true;
    }
    if (this.dirty.status) {
      this.dirty.status = false;
      this.updateStatus();
    }
    this.requestRender();
  }

  private updateSurface(): void {
    const geometry = this.surface.geometry;
    geometry.disposeBoundsTree();
    geometry.dispose();
    const next = new BufferGeometry();
    this.surface.geometry = next;
    this.triangles = 0;
    this.colors = null;
    this.cursor.visible = false;
    try {
      const mesh = decodeTriangles(
        this.model.get(TRAITS.meshVertices),
        this.model.get(TRAITS.meshFaces),
        "surface",
      );
      const shaded = creasedTriangles(mesh.positions, mesh.indices, CREASE_DEG);
      next.setAttribute("position", new BufferAttribute(shaded.positions, 3));
      next.setAttribute("normal", new BufferAttribute(shaded.normals, 3));
      this.triangles = mesh.indices.length / 3;
      this.colors = new BufferAttribute(new Float32Array(this.triangles * 9), 3);
      next.setAttribute("color", this.colors);
      if (this.triangles > 0) next.computeBoundsTree();
      this.bounds = boundingSphere(mesh.positions);
      this.cursor.scale.setScalar(this.bounds.radius * 0.012);
      // Framed at the next frame that has a real size: a view is often created before it
      // is attached to the page (zero width), and framing then would use a wrong aspect.
      this.needsFraming = true;
      if (this.localError.startsWith("surface")) this.localError = "";
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
    }
  }

  private updateShadows(): void {
    this.placements = parsePlacements(this.model.get(TRAITS.placements));
    const selected = numberTrait(this.model, TRAITS.selected, -1);
    const old = this.shadows.geometry;
    old.dispose();
    const next = new BufferGeometry();
    this.shadows.geometry = next;
    try {
      const mesh = decodeTriangles(
        this.model.get(TRAITS.shadowsVertices),
        this.model.get(TRAITS.shadowsFaces),
        "shadows",
      );
      next.setAttribute("position", new BufferAttribute(mesh.positions, 3));
      next.setIndex(new BufferAttribute(mesh.indices, 1));
      next.computeVertexNormals();
      const faces = mesh.indices.length / 3;
      const chosen = this.placements.find((p) => p.id === selected);
      for (const g of shadowGroups(faces, chosen ? chosen.shadow : null)) {
        next.addGroup(g.start, g.count, g.materialIndex);
      }
      if (this.localError.startsWith("shadows")) this.localError = "";
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
    }
  }

  /** Decodes the region and candidate labels and repaints every face. */
  private updateColors(): void {
    const faceCount = this.triangles;
    let mask: Uint8Array | null = null;
    let labels: Int32Array | null = null;
    try {
      labels = decodeLabels(this.model.get(TRAITS.segmentLabels), faceCount);
      mask = decodeMask(this.model.get(TRAITS.regionMask), faceCount);
      if (this.localError.startsWith("segment") || this.localError.startsWith("region")) {
        this.localError = "";
      }
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
    }
    if (labels !== this.faces.labels) {
      this.labelFaces = labels ? facesByLabel(labels) : new Map();
    }
    const hover = labels === null ? null : this.faces.hover;
    this.faces = { mask, labels, hover };
    let inRegion = 0;
    if (mask) for (const m of mask) if (m !== 0) inRegion++;
    this.root.dataset.regionFaces = String(inRegion);
    const colors = this.colors;
    if (colors) {
      paintFaces(colors.array as Float32Array, this.faces, PALETTE);
      colors.needsUpdate = true;
    }
  }

  /** Highlights the candidate region with this label (null: none); only its faces are repainted. */
  private setHover(label: number | null): void {
    const previous = this.faces.hover;
    if (label === previous) return;
    this.faces = { ...this.faces, hover: label };
    this.root.dataset.hoverLabel = label === null ? "" : String(label);
    const colors = this.colors;
    if (!colors) return;
    const array = colors.array as Float32Array;
    if (previous !== null) paintFaces(array, this.faces, PALETTE, this.labelFaces.get(previous));
    if (label !== null) paintFaces(array, this.faces, PALETTE, this.labelFaces.get(label));
    colors.needsUpdate = true;
  }

  private updateSuggestion(): void {
    this.suggestions = parseSuggestions(this.model.get(TRAITS.suggestions));
    const old = this.suggestion.geometry;
    old.dispose();
    const next = new BufferGeometry();
    this.suggestion.geometry = next;
    try {
      const mesh = decodeTriangles(
        this.model.get(TRAITS.suggestionVertices),
        this.model.get(TRAITS.suggestionFaces),
        "suggestion",
      );
      next.setAttribute("position", new BufferAttribute(mesh.positions, 3));
      next.setIndex(new BufferAttribute(mesh.indices, 1));
      next.computeVertexNormals();
      this.root.dataset.suggestionFaces = String(mesh.indices.length / 3);
      if (this.localError.startsWith("suggestion")) this.localError = "";
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.localError = err.message;
      this.root.dataset.suggestionFaces = "0";
    }
  }

  /** The index of the suggestion shown, or -1 when none is. */
  private shownSuggestion(): number {
    const index = numberTrait(this.model, TRAITS.suggestionIndex, -1);
    return Number.isInteger(index) && index >= 0 && index < this.suggestions.length ? index : -1;
  }

  private updateStatus(): void {
    const selected = numberTrait(this.model, TRAITS.selected, -1);
    this.counts.textContent = statusText({
      placements: this.placements.length,
      selected,
      operations: numberTrait(this.model, TRAITS.logLength, 0),
      pending: this.pending.size,
    });
    this.errorLine.textContent = stringTrait(this.model, TRAITS.error) || this.localError;
    this.errorLine.title = this.errorLine.textContent;
    this.deleteButton.disabled = selected < 0;
    this.undoButton.disabled = this.model.get(TRAITS.canUndo) !== true;
    this.redoButton.disabled = this.model.get(TRAITS.canRedo) !== true;
    this.root.dataset.placements = String(this.placements.length);
    this.root.dataset.selected = String(selected);
    const shown = this.shownSuggestion();
    this.suggestionLine.textContent = suggestionText(this.suggestions, shown);
    this.suggestionLine.title = this.suggestionLine.textContent;
    this.acceptButton.disabled = shown < 0;
    this.rejectButton.disabled = shown < 0;
    this.previousButton.disabled = this.suggestions.length < 2;
    this.nextButton.disabled = this.suggestions.length < 2;
    this.root.dataset.suggestions = String(this.suggestions.length);
    this.root.dataset.suggestion = String(shown);
  }

  private frameCamera(): void {
    if (!this.bounds) return;
    const { center, radius } = this.bounds;
    const f = frameSphere(radius, FOV, this.camera.aspect);
    const c = new Vector3(center[0], center[1], center[2]);
    const dir = new Vector3(VIEW_DIRECTION[0], VIEW_DIRECTION[1], VIEW_DIRECTION[2]);
    this.camera.position.copy(c).addScaledVector(dir, f.distance);
    this.camera.near = f.near;
    this.camera.far = f.far;
    this.camera.updateProjectionMatrix();
    if (this.controls) {
      this.controls.target.copy(c);
      this.controls.minDistance = f.minDistance;
      this.controls.maxDistance = f.maxDistance;
      this.controls.update();
    }
  }

  /** Called when the stage or the height trait changes; the size is applied at the next frame. */
  private resize(): void {
    const height = Math.max(120, Math.round(numberTrait(this.model, TRAITS.height, 480)));
    this.stage.style.height = `${height}px`;
    this.requestRender();
  }

  /** Matches the canvas to the stage; returns whether the stage has a real size. */
  private fitToStage(renderer: WebGLRenderer): boolean {
    const width = Math.floor(this.stage.clientWidth);
    const height = Math.floor(this.stage.clientHeight);
    if (width <= 0 || height <= 0) return false;
    const canvas = renderer.domElement;
    if (canvas.clientWidth !== width || canvas.clientHeight !== height) {
      renderer.setSize(width, height, true);
      this.camera.aspect = width / height;
      this.camera.updateProjectionMatrix();
    }
    return true;
  }

  // ------------------------------------------------------------------ drawing

  private requestRender(): void {
    if (this.frame !== 0 || this.disposed) return;
    this.frame = requestAnimationFrame(() => {
      this.frame = 0;
      this.draw();
    });
  }

  private draw(): void {
    const renderer = this.renderer;
    if (!renderer || this.disposed) return;
    // Not laid out yet (e.g. created before being attached, or in a hidden tab): the
    // ResizeObserver asks for a frame again once the stage has a size.
    if (!this.fitToStage(renderer)) return;
    if (this.needsFraming) {
      this.needsFraming = false;
      this.frameCamera();
    }
    if (this.hover) this.updateCursor(this.hover.x, this.hover.y);
    // With damping, update() keeps emitting "change" (and so new frames) until it settles.
    this.controls?.update();
    renderer.render(this.scene, this.camera);
    if (this.triangles > 0 && this.root.dataset.ready !== "1") {
      this.root.dataset.ready = "1";
    }
  }

  // ------------------------------------------------------------------ input

  private hitAt(clientX: number, clientY: number): Intersection | null {
    const renderer = this.renderer;
    if (!renderer || this.triangles === 0) return null;
    const [x, y] = toNdc(clientX, clientY, renderer.domElement.getBoundingClientRect());
    this.raycaster.setFromCamera(new Vector2(x, y), this.camera);
    const hits = this.raycaster.intersectObject(this.surface, false);
    return hits[0] ?? null;
  }

  private updateCursor(clientX: number, clientY: number): void {
    const hit = this.hitAt(clientX, clientY);
    this.cursor.visible = hit !== null;
    this.root.dataset.hover = hit ? "1" : "0";
    const face = hit?.face ? triangleOfVertex(hit.face.a) : -1;
    this.setHover(labelAt(this.faces.labels, face));
    if (hit) {
      this.cursor.position.copy(hit.point);
      const n = hit.face?.normal;
      if (n) this.cursor.position.addScaledVector(n, this.cursor.scale.x * 0.5);
    }
  }

  private onPointerDown(e: PointerEvent): void {
    this.down = { x: e.clientX, y: e.clientY, button: e.button, pointerId: e.pointerId };
    this.root.focus({ preventScroll: true });
  }

  private onPointerUp(e: PointerEvent): void {
    const up = { x: e.clientX, y: e.clientY, button: e.button, pointerId: e.pointerId };
    const click = isClick(this.down, up);
    this.down = null;
    if (!click) return;
    const hit = this.hitAt(e.clientX, e.clientY);
    if (!hit?.face) return;
    const p = hit.point;
    const point = [p.x, p.y, p.z] as const;
    const face = triangleOfVertex(hit.face.a);
    if (e.altKey || this.regionMode) {
      this.setRegionMode(false);
      this.send(regionIntent(point, face));
    } else {
      this.send(pickIntent(point, face));
    }
  }

  private setRegionMode(on: boolean): void {
    this.regionMode = on;
    this.regionButton.setAttribute("aria-pressed", on ? "true" : "false");
    this.stage.classList.toggle("tabby-region-mode", on);
  }

  private onPointerMove(e: PointerEvent): void {
    this.hover = { x: e.clientX, y: e.clientY };
    this.requestRender();
  }

  private onPointerLeave(): void {
    this.hover = null;
    this.cursor.visible = false;
    this.root.dataset.hover = "0";
    this.setHover(null);
    this.requestRender();
  }

  private onKeyDown(e: KeyboardEvent): void {
    const selected = numberTrait(this.model, TRAITS.selected, -1);
    const action = keyAction(e, {
      selection: selected >= 0,
      suggestion: this.shownSuggestion() >= 0,
    });
    if (action === null) {
      if (e.key === "Escape" && this.regionMode) this.setRegionMode(false);
      return;
    }
    e.preventDefault();
    e.stopPropagation();
    // Holding a key repeats undo, redo and cycling, never a one-off action.
    const repeats = ["undo", "redo", "previous", "next"].includes(action);
    if (e.repeat && !repeats) return;
    if (action === "undo") this.send(undoIntent());
    else if (action === "redo") this.send(redoIntent());
    else if (action === "remove") this.removeSelected();
    else if (action === "deselect") this.send(selectIntent(null));
    else if (action === "accept") this.acceptShown();
    else if (action === "reject") this.rejectShown();
    else this.cycle(action === "previous" ? -1 : 1);
  }

  private acceptShown(): void {
    const shown = this.shownSuggestion();
    if (shown >= 0) this.send(acceptIntent(shown));
  }

  private rejectShown(): void {
    if (this.shownSuggestion() >= 0) this.send(rejectIntent());
  }

  private cycle(step: -1 | 1): void {
    if (this.suggestions.length > 1) this.send(cycleIntent(step));
  }

  private removeSelected(): void {
    const selected = numberTrait(this.model, TRAITS.selected, -1);
    if (selected >= 0) this.send(removeIntent(selected));
  }

  // ------------------------------------------------------------------ kernel

  private send(intent: Intent): void {
    this.pending.set(intent.id, intent.type);
    this.model.send(intent);
    this.updateStatus();
  }

  private onReply(msg: unknown): void {
    const reply = parseReply(msg);
    if (reply && this.pending.delete(reply.id)) this.updateStatus();
  }

  // ------------------------------------------------------------------ teardown

  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    if (this.frame !== 0) cancelAnimationFrame(this.frame);
    this.frame = 0;
    this.resizeObserver?.disconnect();
    this.events.abort();
    for (const [event, handler] of this.modelHandlers) this.model.off(event, handler);
    this.controls?.dispose();
    this.surface.geometry.disposeBoundsTree();
    this.surface.geometry.dispose();
    this.surface.material.dispose();
    this.shadows.geometry.dispose();
    for (const m of this.shadows.material) m.dispose();
    this.cursor.geometry.dispose();
    this.cursor.material.dispose();
    this.suggestion.geometry.dispose();
    this.suggestion.material.dispose();
    if (this.renderer) {
      this.renderer.dispose();
      this.renderer.forceContextLoss();
      this.renderer.domElement.remove();
    }
    this.root.remove();
  }
}

function initialize(): void {
  // Nothing is shared between the views of one model: each view draws the traits itself.
}

function render({ model, el }: { model: AnyModel; el: HTMLElement }): () => void {
  const view = new TabbyView(model, el);
  return () => view.dispose();
}

export default { initialize, render };
