// Alt+wheel turns and Shift+wheel scales the selected placement: the browser previews each
// step, and one burst of wheel events is one `move`, sent once the wheel settles.

import { WHEEL_SETTLE_MS, WheelGesture } from "./gestures";
import { type Intent, moveIntent, type PlacementSummary } from "./protocol";

export interface WheelHost {
  selected(): PlacementSummary | null;
  send(intent: Intent, then?: () => void): void;
}

export interface WheelPreview {
  previewSelection(rotation: number, scale: number): void;
  expectKernel(): void;
  clearPreview(): void;
}

export class WheelTool {
  private readonly wheel = new WheelGesture();
  private timer = 0;

  constructor(
    private readonly host: WheelHost,
    private readonly preview: WheelPreview,
  ) {}

  onWheel(e: WheelEvent): void {
    const p = this.host.selected();
    if (!p || !(e.altKey || e.shiftKey)) return;
    e.preventDefault();
    e.stopPropagation(); // not a zoom
    const tool = e.altKey ? "rotate" : "scale";
    const base = tool === "rotate" ? p.rotation : p.scale;
    // Shift+wheel is a horizontal scroll on some systems: deltaX then carries it.
    const value = this.wheel.push(tool, p.id, base, e.deltaY || e.deltaX, performance.now());
    this.preview.previewSelection(
      tool === "rotate" ? value : p.rotation,
      tool === "scale" ? value : p.scale,
    );
    clearTimeout(this.timer);
    this.timer = window.setTimeout(() => this.settle(), WHEEL_SETTLE_MS + 10);
  }

  private settle(): void {
    if (!this.wheel.due(performance.now())) {
      this.timer = window.setTimeout(() => this.settle(), 50);
      return;
    }
    const burst = this.wheel.take();
    if (!burst) return;
    const change = burst.tool === "rotate" ? { rotation: burst.value } : { scale: burst.value };
    this.preview.expectKernel();
    this.host.send(moveIntent(burst.target, change), () => this.preview.clearPreview());
  }

  dispose(): void {
    clearTimeout(this.timer);
  }
}
