// Pointer and wheel gestures as pure state machines, so that "one logged operation per
// gesture" is testable without a browser.
//
// A press becomes a click (released within a few pixels), an orbit (a press on empty
// surface that moves: the camera controls own it), or a drag of some tool (a press on the
// selected placement moves it, on a handle turns or scales it, on a palette element drops
// it): the drag shows a preview on every move and commits once, on release.

export type Tool = "move" | "rotate" | "scale" | "place" | "line";

export type GestureState =
  | { readonly kind: "idle" }
  | {
      readonly kind: "pressed";
      readonly tool: Tool | null;
      readonly x0: number;
      readonly y0: number;
      readonly pointerId: number;
    }
  | {
      readonly kind: "dragging";
      readonly tool: Tool;
      readonly x0: number;
      readonly y0: number;
      readonly pointerId: number;
    };

export type GestureEvent =
  | {
      readonly kind: "down";
      readonly x: number;
      readonly y: number;
      readonly button: number;
      readonly pointerId: number;
      /** What the press is on: a tool to drag, or null (empty surface: click or orbit). */
      readonly tool: Tool | null;
    }
  | { readonly kind: "move"; readonly x: number; readonly y: number; readonly pointerId: number }
  | { readonly kind: "up"; readonly x: number; readonly y: number; readonly pointerId: number }
  | { readonly kind: "cancel" };

export type GestureAction =
  | { readonly kind: "none" }
  | { readonly kind: "click"; readonly x: number; readonly y: number }
  | { readonly kind: "start"; readonly tool: Tool; readonly x: number; readonly y: number }
  | { readonly kind: "update"; readonly tool: Tool; readonly x: number; readonly y: number }
  | { readonly kind: "commit"; readonly tool: Tool; readonly x: number; readonly y: number }
  | { readonly kind: "cancel"; readonly tool: Tool };

export const IDLE: GestureState = { kind: "idle" };
const NONE: GestureAction = { kind: "none" };

/** CSS pixels a press may move and still be a click. */
export const CLICK_TOLERANCE = 4;

/** The next state and what the view should do, for one pointer event. */
export function step(state: GestureState, event: GestureEvent): [GestureState, GestureAction] {
  if (event.kind === "cancel") {
    return [IDLE, state.kind === "dragging" ? { kind: "cancel", tool: state.tool } : NONE];
  }
  if (event.kind === "down") {
    if (event.button !== 0) return [IDLE, NONE];
    const pressed: GestureState = {
      kind: "pressed",
      tool: event.tool,
      x0: event.x,
      y0: event.y,
      pointerId: event.pointerId,
    };
    return [pressed, NONE];
  }
  if (state.kind === "idle" || event.pointerId !== state.pointerId) return [state, NONE];
  const far = Math.hypot(event.x - state.x0, event.y - state.y0) >= CLICK_TOLERANCE;
  if (event.kind === "move") {
    if (state.kind === "dragging") {
      return [state, { kind: "update", tool: state.tool, x: event.x, y: event.y }];
    }
    if (!far) return [state, NONE];
    if (state.tool === null) return [IDLE, NONE]; // an orbit: the camera controls have it
    return [
      { ...state, kind: "dragging", tool: state.tool },
      { kind: "start", tool: state.tool, x: event.x, y: event.y },
    ];
  }
  // up
  if (state.kind === "dragging") {
    return [IDLE, { kind: "commit", tool: state.tool, x: event.x, y: event.y }];
  }
  if (far) return [IDLE, NONE];
  return [IDLE, { kind: "click", x: event.x, y: event.y }];
}

/** Degrees per wheel notch (deltaY 100) with Alt; scale factor per notch with Shift. */
export const WHEEL_DEGREES = 15;
export const WHEEL_SCALE = 1.1;
/** The wheel has settled (one operation is sent) this long after its last event. */
export const WHEEL_SETTLE_MS = 300;

export type WheelTool = "rotate" | "scale";

/**
 * Alt+wheel turns, Shift+wheel scales the selected placement; the turns of one burst of
 * wheel events add up to one value, sent as one operation once the wheel settles.
 */
export class WheelGesture {
  private tool: WheelTool | null = null;
  private target = -1;
  private base = 0;
  private notches = 0;
  private last = -Infinity;

  /** Adds one wheel event; returns the value to preview (rotation in degrees, or scale). */
  push(tool: WheelTool, target: number, base: number, deltaY: number, now: number): number {
    if (this.tool !== tool || this.target !== target) {
      this.tool = tool;
      this.target = target;
      this.base = base;
      this.notches = 0;
    }
    // Trackpads send small deltas, wheels +-100 (or +-3 lines): clamp one event to a notch.
    this.notches += Math.max(-1, Math.min(1, -deltaY / 100));
    this.last = now;
    return this.value();
  }

  private value(): number {
    return this.tool === "rotate"
      ? this.base + WHEEL_DEGREES * this.notches
      : this.base * WHEEL_SCALE ** this.notches;
  }

  /** Whether a burst is waiting and the wheel has been still long enough. */
  due(now: number): boolean {
    return this.tool !== null && now - this.last >= WHEEL_SETTLE_MS;
  }

  /** The settled burst (and forget it), or null. */
  take(): { readonly tool: WheelTool; readonly target: number; readonly value: number } | null {
    if (this.tool === null) return null;
    const out = { tool: this.tool, target: this.target, value: this.value() };
    this.tool = null;
    this.target = -1;
    return out;
  }
}

/** Screen angle (degrees, counter-clockwise, y down on screen) of (x, y) around (cx, cy). */
export function screenAngle(cx: number, cy: number, x: number, y: number): number {
  return (Math.atan2(-(y - cy), x - cx) * 180) / Math.PI;
}

/** The rotation a handle drag from (x0, y0) to (x, y) around (cx, cy) gives, from `base`. */
export function dragRotation(
  base: number,
  c: readonly [number, number],
  from: readonly [number, number],
  to: readonly [number, number],
): number {
  let d = screenAngle(c[0], c[1], to[0], to[1]) - screenAngle(c[0], c[1], from[0], from[1]);
  d = ((((d + 180) % 360) + 360) % 360) - 180;
  return base + d;
}

/** The scale a handle drag gives: distance from the centre, relative to where it started. */
export function dragScale(
  base: number,
  c: readonly [number, number],
  from: readonly [number, number],
  to: readonly [number, number],
): number {
  const d0 = Math.hypot(from[0] - c[0], from[1] - c[1]);
  const d1 = Math.hypot(to[0] - c[0], to[1] - c[1]);
  if (!(d0 > 1)) return base;
  return Math.max(0.05, Math.min(20, (base * d1) / d0));
}
