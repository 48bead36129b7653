import { describe, expect, it } from "vitest";
import { isClick, toNdc } from "./pointer";

const down = { x: 100, y: 100, button: 0, pointerId: 1 };

describe("isClick", () => {
  it("accepts a press and release in place", () => {
    expect(isClick(down, { x: 102, y: 101, button: 0, pointerId: 1 })).toBe(true);
  });

  it("rejects drags, other buttons, other pointers and releases without a press", () => {
    expect(isClick(down, { x: 110, y: 100, button: 0, pointerId: 1 })).toBe(false);
    expect(isClick({ ...down, button: 2 }, { x: 100, y: 100, button: 2, pointerId: 1 })).toBe(
      false,
    );
    expect(isClick(down, { x: 100, y: 100, button: 0, pointerId: 2 })).toBe(false);
    expect(isClick(null, { x: 100, y: 100, button: 0, pointerId: 1 })).toBe(false);
  });
});

describe("toNdc", () => {
  const rect = { left: 10, top: 20, width: 200, height: 100 };

  it("maps the corners and centre of the canvas", () => {
    expect(toNdc(10, 20, rect)).toEqual([-1, 1]);
    expect(toNdc(210, 120, rect)).toEqual([1, -1]);
    expect(toNdc(110, 70, rect)).toEqual([0, 0]);
  });

  it("does not divide by zero for a collapsed canvas", () => {
    const [x, y] = toNdc(0, 0, { left: 0, top: 0, width: 0, height: 0 });
    expect(Number.isFinite(x) && Number.isFinite(y)).toBe(true);
  });
});
