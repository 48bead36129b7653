// Tools: what pointer, wheel and keys do on the canvas. Clicks place or select; a drag
// from the palette drops an element; a drag on the selected placement moves it; the
// on-canvas handles (and Alt / Shift + wheel) turn and scale it. Every drag previews a
// shadow bent in the browser (shadows.ts) and commits one intent on release.

import {
  dragRotation,
  dragScale,
  type GestureEvent,
  type GestureState,
  IDLE,
  step,
  type Tool,
} from "./gestures";
import { Handles } from "./handles";
import { type KeyAction, keyAction } from "./keys";
import type { Hit } from "./picking";
import {
  dropIntent,
  type Intent,
  moveIntent,
  type PlacementSummary,
  pasteIntent,
  pickIntent,
  regionIntent,
  strokeIntent,
} from "./protocol";
import type { Scene3D } from "./scene";
import { bendShape, type Pose, type Shape } from "./shadows";
import { WheelTool } from "./wheel";

/** What the tools need of the view. */
export interface ToolHost {
  readonly scene: Scene3D;
  readonly root: HTMLElement;
  readonly stage: HTMLElement;
  selected(): PlacementSummary | null;
  shapeOf(p: PlacementSummary): Shape | null;
  paletteShape(name: string): Shape | null;
  /** Sends an intent; `then` runs once the kernel has answered (its state is drawn). */
  send(intent: Intent, then?: () => void): void;
  /** Shows where a drop at `hit` would fill (null: stop tinting). */
  tint(hit: Hit | null): void;
  /** The candidate region under the hover point (null: none). */
  hover(hit: Hit | null): void;
  choose(name: string): void;
  keyAction(action: KeyAction, repeat: boolean): void;
  keyContext(): { selection: boolean; suggestion: boolean };
  notify(message: string): void;
  /** The Line or Region mode changed. */
  modesChanged(): void;
}

interface Drag {
  readonly tool: Tool;
  readonly element: string;
  readonly target: PlacementSummary | null;
  pose: Pose | null;
  hit: Hit | null;
}

export class Tools {
  private gesture: GestureState = IDLE;
  private drag: Drag | null = null;
  private press: {
    element: string;
    target: PlacementSummary | null;
    tool: Tool | null;
    x0: number;
    y0: number;
    alt: boolean;
  } | null = null;
  private lastHit: Hit | null = null;
  private pointer: { x: number; y: number } | null = null;
  private readonly wheel: WheelTool;
  private clipboard: number | null = null;
  private awaiting = false;
  regionMode = false;
  /** Drawing a line (the Line button): a drag on the part is a stroke, not an orbit. */
  lineMode = false;
  private stroke: Hit[] = [];
  private readonly handles: Handles;

  constructor(
    private readonly host: ToolHost,
    signal: AbortSignal,
  ) {
    this.handles = new Handles(host.stage);
    const on = <K extends keyof HTMLElementEventMap>(
      node: HTMLElement | Document,
      type: K,
      fn: (e: HTMLElementEventMap[K]) => void,
      capture = false,
    ): void => node.addEventListener(type, fn as EventListener, { signal, capture });
    // Capture on the stage: runs before the camera controls' own listeners on the canvas,
    // so a press that starts a tool can keep the camera from orbiting.
    on(host.stage, "pointerdown", (e) => this.onDown(e), true);
    this.wheel = new WheelTool(host, this);
    signal.addEventListener("abort", () => this.wheel.dispose());
    on(host.stage, "wheel", (e) => this.wheel.onWheel(e), true);
    on(document, "pointermove", (e) => this.onMove(e));
    // Hover on the stage itself: a listener on the document sees the shadow host, not the
    // canvas, where the view is inside a shadow root (marimo).
    on(host.stage, "pointermove", (e) => this.onHover(e));
    on(document, "pointerup", (e) => this.onUp(e));
    on(document, "pointercancel", () => this.feed({ kind: "cancel" }));
    on(host.stage, "pointerleave", () => this.onLeave());
    on(host.root, "keydown", (e) => this.onKey(e));
  }

  /** A press on a palette tile: a drag (drop it) or a click (choose it). */
  pressPalette(name: string, e: PointerEvent): void {
    this.press = {
      element: name,
      target: null,
      tool: "place",
      x0: e.clientX,
      y0: e.clientY,
      alt: false,
    };
    this.feed({
      kind: "down",
      x: e.clientX,
      y: e.clientY,
      button: 0,
      pointerId: e.pointerId,
      tool: "place",
    });
  }

  /** The Line and Region buttons' modes (at most one is on). */
  setMode(mode: "line" | "region" | null): void {
    this.lineMode = mode === "line";
    this.regionMode = mode === "region";
    this.host.stage.classList.toggle("tabby-region-mode", mode !== null);
    this.host.modesChanged();
  }

  private hitAt(x: number, y: number): Hit | null {
    return this.host.scene.picker.hitAt(x, y, this.host.scene.canvas);
  }

  /** Whether `hit` is on the selected placement's footprint (same side of the part). */
  private onSelected(hit: Hit, p: PlacementSummary): boolean {
    const shape = this.host.shapeOf(p);
    const r = ((shape?.size ?? 0) / 2) * p.scale;
    const d = Math.hypot(
      hit.point[0] - p.point[0],
      hit.point[1] - p.point[1],
      hit.point[2] - p.point[2],
    );
    const facing =
      hit.normal[0] * p.normal[0] + hit.normal[1] * p.normal[1] + hit.normal[2] * p.normal[2];
    return d <= r && facing > 0;
  }

  private onDown(e: PointerEvent): void {
    const handleTool = (e.target as HTMLElement).dataset?.tool as Tool | undefined;
    const sel = this.host.selected();
    let tool: Tool | null = null;
    if (e.button === 0 && sel && (handleTool === "rotate" || handleTool === "scale"))
      tool = handleTool;
    else if (e.button === 0 && sel && this.lineMode) {
      if (this.hitAt(e.clientX, e.clientY)) tool = "line";
    } else if (e.button === 0 && sel && !e.altKey && !this.regionMode) {
      const hit = this.hitAt(e.clientX, e.clientY);
      if (hit && this.onSelected(hit, sel)) tool = "move";
    }
    if (tool !== null) {
      e.preventDefault();
      if (this.host.scene.controls) this.host.scene.controls.enabled = false;
    }
    this.press = { element: "", target: sel, tool, x0: e.clientX, y0: e.clientY, alt: e.altKey };
    this.host.root.focus({ preventScroll: true });
    this.feed({
      kind: "down",
      x: e.clientX,
      y: e.clientY,
      button: e.button,
      pointerId: e.pointerId,
      tool,
    });
  }

  private onMove(e: PointerEvent): void {
    this.pointer = { x: e.clientX, y: e.clientY };
    if (this.gesture.kind !== "idle") {
      this.feed({ kind: "move", x: e.clientX, y: e.clientY, pointerId: e.pointerId });
    }
  }

  private onHover(e: PointerEvent): void {
    if (this.drag === null && e.target === this.host.scene.canvas) {
      this.lastHit = this.hitAt(e.clientX, e.clientY);
      this.host.hover(this.lastHit);
    }
  }

  private onUp(e: PointerEvent): void {
    this.feed({ kind: "up", x: e.clientX, y: e.clientY, pointerId: e.pointerId });
    if (this.host.scene.controls) this.host.scene.controls.enabled = true;
  }

  private onLeave(): void {
    if (this.drag) return;
    this.lastHit = null;
    this.pointer = null;
    this.host.hover(null);
  }

  private feed(event: GestureEvent): void {
    const [next, action] = step(this.gesture, event);
    this.gesture = next;
    const press = this.press;
    if (action.kind === "click") {
      if (press?.tool === "place") this.host.choose(press.element);
      else this.click(action.x, action.y, event.kind === "up");
    } else if (action.kind === "start" && press) {
      this.drag = {
        tool: action.tool,
        element: press.element,
        target: press.target,
        pose: null,
        hit: null,
      };
      this.host.stage.classList.add("tabby-dragging");
      this.update(action.x, action.y);
    } else if (action.kind === "update") {
      this.update(action.x, action.y);
    } else if (action.kind === "commit") {
      this.update(action.x, action.y);
      this.commit();
    } else if (action.kind === "cancel") {
      this.end();
    }
  }

  private click(x: number, y: number, isUp: boolean): void {
    if (!isUp) return;
    const hit = this.hitAt(x, y);
    if (!hit) return;
    if (this.press?.alt || this.regionMode) {
      this.setMode(null);
      this.host.send(regionIntent(hit.point, hit.face));
    } else {
      this.host.send(pickIntent(hit.point, hit.face));
    }
  }

  /** The drag's preview at pointer (x, y): the pose, the bent shadow and the tint. */
  private update(x: number, y: number): void {
    const drag = this.drag;
    if (!drag) return;
    const p = drag.target;
    let pose: Pose | null = null;
    let shape: Shape | null = null;
    if (drag.tool === "line") {
      const hit = this.hitAt(x, y);
      const last = this.stroke[this.stroke.length - 1];
      if (
        hit &&
        (!last || hit.face !== last.face || hit.point.some((v, i) => v !== last.point[i]))
      ) {
        this.stroke.push(hit);
      }
      this.host.scene.setStroke(this.stroke.map((h) => h.point));
      return;
    }
    if (drag.tool === "place" || drag.tool === "move") {
      const hit = this.hitAt(x, y);
      drag.hit = hit;
      this.host.tint(hit);
      shape =
        drag.tool === "place" ? this.host.paletteShape(drag.element) : p && this.host.shapeOf(p);
      if (hit) {
        pose = {
          center: hit.point,
          normal: hit.normal,
          rotation: p && drag.tool === "move" ? p.rotation : 0,
          scale: p && drag.tool === "move" ? p.scale : 1,
        };
      }
    } else if (p) {
      shape = this.host.shapeOf(p);
      const c = this.host.scene.project(p.point);
      const start: [number, number] | null = this.press ? [this.press.x0, this.press.y0] : null;
      if (c && start) {
        const rotation =
          drag.tool === "rotate" ? dragRotation(p.rotation, c, start, [x, y]) : p.rotation;
        const scale = drag.tool === "scale" ? dragScale(p.scale, c, start, [x, y]) : p.scale;
        pose = { center: p.point, normal: p.normal, rotation, scale };
      }
    }
    drag.pose = pose;
    this.host.scene.setPreview(
      pose && shape ? bendShape(shape, pose, this.host.scene.picker.closest) : null,
    );
    this.host.root.dataset.previewFaces = String(this.host.scene.previewFaces);
  }

  private commit(): void {
    const drag = this.drag;
    if (!drag) return;
    const p = drag.target;
    let intent: Intent | null = null;
    if (drag.tool === "line") {
      const hits = this.stroke;
      this.end();
      this.setMode(null);
      if (hits.length >= 2) this.host.send(strokeIntent(hits));
      return;
    }
    if (drag.tool === "place" && drag.hit)
      intent = dropIntent(drag.element, drag.hit.point, drag.hit.face);
    else if (drag.tool === "move" && p && drag.hit) intent = moveIntent(p.id, { at: drag.hit });
    else if (drag.tool === "rotate" && p && drag.pose)
      intent = moveIntent(p.id, { rotation: drag.pose.rotation });
    else if (drag.tool === "scale" && p && drag.pose)
      intent = moveIntent(p.id, { scale: drag.pose.scale });
    if (intent) {
      // The browser's shadow stays until the kernel's exact one is drawn.
      this.drag = null;
      this.host.stage.classList.remove("tabby-dragging");
      this.host.tint(null);
      this.expectKernel();
      this.host.send(intent, () => this.previewIfIdle(null));
    } else {
      this.end();
    }
  }

  private previewIfIdle(bent: null): void {
    if (this.drag === null) {
      this.host.scene.setPreview(bent);
      this.host.root.dataset.previewFaces = "0";
    }
  }

  private end(): void {
    this.drag = null;
    this.stroke = [];
    this.host.scene.setStroke(null);
    this.host.stage.classList.remove("tabby-dragging");
    this.host.tint(null);
    this.previewIfIdle(null);
  }

  /** A live preview of the selection with another rotation or scale (the panel's sliders). */
  previewSelection(rotation: number, scale: number): void {
    const p = this.host.selected();
    const shape = p && this.host.shapeOf(p);
    if (!p || !shape || this.drag) return;
    const pose = { center: p.point, normal: p.normal, rotation, scale };
    this.host.scene.setPreview(bendShape(shape, pose, this.host.scene.picker.closest));
    this.host.root.dataset.previewFaces = String(this.host.scene.previewFaces);
  }

  clearPreview(): void {
    this.previewIfIdle(null);
  }

  /** The preview is to be replaced by the kernel's next shadows (see `kernelDrew`). */
  expectKernel(): void {
    this.awaiting = true;
  }

  /** New shadows from the kernel: the exact shadow replaces the browser's preview. */
  kernelDrew(): void {
    if (!this.awaiting) return;
    this.awaiting = false;
    this.previewIfIdle(null);
  }

  /** Positions the rotate and scale handles beside the selected placement (every frame). */
  placeHandles(): void {
    const p = this.drag || this.host.scene.solidShown ? null : this.host.selected();
    const shape = p && this.host.shapeOf(p);
    this.handles.place(p && shape ? { ...p, size: shape.size } : null, this.host.scene);
  }

  private onKey(e: KeyboardEvent): void {
    if ((e.target as HTMLElement).closest?.(".tabby-panel")) return; // typing in a field
    const ctx = { ...this.host.keyContext(), clipboard: this.clipboard !== null };
    const action = keyAction(e, ctx);
    if (action === null) {
      if (e.key === "Escape" && (this.regionMode || this.lineMode)) this.setMode(null);
      return;
    }
    e.preventDefault();
    e.stopPropagation();
    if (action === "copy") {
      this.clipboard = this.host.selected()?.id ?? null;
      this.host.root.dataset.copied = String(this.clipboard ?? "");
    } else if (action === "paste") {
      const hit = this.pointer ? this.hitAt(this.pointer.x, this.pointer.y) : this.lastHit;
      if (this.clipboard === null) return;
      if (!hit) this.host.notify("move the pointer over the part to paste there");
      else this.host.send(pasteIntent(this.clipboard, hit.point, hit.face));
    } else {
      this.host.keyAction(action, e.repeat);
    }
  }
}
