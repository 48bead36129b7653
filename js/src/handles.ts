// The on-canvas handles of the selected placement: a round one to turn it and a square
// one to scale it, beside it along its own axes (DOM elements over the canvas, so that
// the tools can tell a press on a handle from a press on the part).

import type { Vec3 } from "./shadows";
import { tangentFrame } from "./shadows";

/** Smallest distance (CSS pixels) of a handle from its placement's centre. */
const HANDLE_GAP = 28;

export interface HandleTarget {
  readonly point: Vec3;
  readonly normal: Vec3;
  readonly rotation: number;
  readonly scale: number;
  /** The element's larger extent, mm. */
  readonly size: number;
}

export class Handles {
  private readonly rotate: HTMLDivElement;
  private readonly scale: HTMLDivElement;

  constructor(private readonly stage: HTMLElement) {
    this.rotate = this.make("rotate", "Drag to turn the selected placement (or Alt+wheel)");
    this.scale = this.make("scale", "Drag to scale the selected placement (or Shift+wheel)");
  }

  private make(tool: "rotate" | "scale", title: string): HTMLDivElement {
    const h = document.createElement("div");
    h.className = "tabby-handle";
    h.dataset.tool = tool;
    h.dataset.testid = `tabby-handle-${tool}`;
    h.title = title;
    h.hidden = true;
    this.stage.append(h);
    return h;
  }

  /** Puts the handles beside `p` (null hides them); `project` maps world to client space. */
  place(p: HandleTarget | null, view: { project(p: Vec3): [number, number] | null }): void {
    if (!p) {
      this.rotate.hidden = this.scale.hidden = true;
      return;
    }
    const stage = this.stage.getBoundingClientRect();
    const f = tangentFrame(p.normal, p.rotation);
    const r = (p.size / 2) * p.scale * 1.35;
    const c = view.project(p.point);
    for (const [h, v] of [
      [this.rotate, f.y],
      [this.scale, f.x],
    ] as const) {
      const s = view.project([p.point[0] + r * v[0], p.point[1] + r * v[1], p.point[2] + r * v[2]]);
      h.hidden = s === null || c === null;
      if (!s || !c) continue;
      // At least HANDLE_GAP pixels out, so a handle never covers a small element's body.
      const d = Math.hypot(s[0] - c[0], s[1] - c[1]);
      const k = d > 0 ? Math.max(1, HANDLE_GAP / d) : 1;
      h.style.left = `${c[0] + k * (s[0] - c[0]) - stage.left}px`;
      h.style.top = `${c[1] + k * (s[1] - c[1]) - stage.top}px`;
    }
  }
}
