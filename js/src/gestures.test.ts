import { describe, expect, it } from "vitest";
import {
  dragRotation,
  dragScale,
  type GestureAction,
  type GestureEvent,
  type GestureState,
  IDLE,
  step,
  type Tool,
  WHEEL_DEGREES,
  WHEEL_SCALE,
  WHEEL_SETTLE_MS,
  WheelGesture,
} from "./gestures";

function run(events: GestureEvent[]): GestureAction[] {
  let state: GestureState = IDLE;
  const actions: GestureAction[] = [];
  for (const e of events) {
    const [next, action] = step(state, e);
    state = next;
    if (action.kind !== "none") actions.push(action);
  }
  return actions;
}

const down = (x: number, y: number, tool: Tool | null, button = 0): GestureEvent => ({
  kind: "down",
  x,
  y,
  button,
  pointerId: 1,
  tool,
});
const move = (x: number, y: number, pointerId = 1): GestureEvent => ({
  kind: "move",
  x,
  y,
  pointerId,
});
const up = (x: number, y: number): GestureEvent => ({ kind: "up", x, y, pointerId: 1 });

describe("step", () => {
  it("press-drag-release on the selection previews every move and commits one move", () => {
    const events = [down(10, 10, "move")];
    for (let i = 1; i <= 30; i++) events.push(move(10 + i, 10));
    events.push(up(40, 10));
    const actions = run(events);
    const commits = actions.filter((a) => a.kind === "commit");
    expect(commits).toEqual([{ kind: "commit", tool: "move", x: 40, y: 10 }]);
    expect(actions[0]).toEqual({ kind: "start", tool: "move", x: 14, y: 10 });
    expect(actions.filter((a) => a.kind === "update")).toHaveLength(26);
    expect(actions.at(-1)?.kind).toBe("commit");
  });

  it("a press that barely moves is a click, not a move", () => {
    expect(run([down(10, 10, "move"), move(12, 11), up(12, 11)])).toEqual([
      { kind: "click", x: 12, y: 11 },
    ]);
  });

  it("a drag on empty surface is an orbit: nothing for the tools", () => {
    expect(run([down(10, 10, null), move(40, 10), move(80, 10), up(80, 10)])).toEqual([]);
  });

  it("ignores other buttons and other pointers, and cancels a drag", () => {
    expect(run([down(10, 10, "move", 2), move(40, 10), up(40, 10)])).toEqual([]);
    expect(run([down(10, 10, "move"), move(40, 10, 2), up(10, 10)])).toEqual([
      { kind: "click", x: 10, y: 10 },
    ]);
    expect(run([down(10, 10, "place"), move(40, 10), { kind: "cancel" }, up(40, 10)])).toEqual([
      { kind: "start", tool: "place", x: 40, y: 10 },
      { kind: "cancel", tool: "place" },
    ]);
  });
});

describe("WheelGesture", () => {
  it("adds up a burst into one value, due once the wheel settles", () => {
    const w = new WheelGesture();
    expect(w.take()).toBeNull();
    expect(w.push("rotate", 3, 10, -100, 0)).toBe(10 + WHEEL_DEGREES);
    expect(w.push("rotate", 3, 999, -100, 50)).toBe(10 + 2 * WHEEL_DEGREES); // base kept
    expect(w.push("rotate", 3, 999, 100, 100)).toBe(10 + WHEEL_DEGREES);
    expect(w.due(100 + WHEEL_SETTLE_MS - 1)).toBe(false);
    expect(w.due(100 + WHEEL_SETTLE_MS)).toBe(true);
    expect(w.take()).toEqual({ tool: "rotate", target: 3, value: 10 + WHEEL_DEGREES });
    expect(w.take()).toBeNull();
    expect(w.due(10_000)).toBe(false);
  });

  it("scales geometrically and clamps a huge delta to one notch", () => {
    const w = new WheelGesture();
    expect(w.push("scale", 1, 2, -5000, 0)).toBeCloseTo(2 * WHEEL_SCALE, 12);
    // Another tool or target starts a new burst.
    expect(w.push("rotate", 1, 0, -50, 10)).toBeCloseTo(WHEEL_DEGREES / 2, 12);
  });
});

describe("handle drags", () => {
  it("turn by the angle swept around the centre (counter-clockwise on screen)", () => {
    // From the right of the centre to above it (screen y grows down): +90 degrees.
    expect(dragRotation(10, [0, 0], [50, 0], [0, -50])).toBeCloseTo(100, 9);
    expect(dragRotation(0, [0, 0], [-50, 1], [-50, -1])).toBeCloseTo(
      -2 * (180 / Math.PI) * Math.atan(1 / 50),
      6,
    );
  });

  it("scale by the distance from the centre, within limits", () => {
    expect(dragScale(1.5, [0, 0], [20, 0], [40, 0])).toBeCloseTo(3, 12);
    expect(dragScale(1, [0, 0], [0, 0], [40, 0])).toBe(1); // started on the centre
    expect(dragScale(1, [0, 0], [20, 0], [20000, 0])).toBe(20);
  });
});
