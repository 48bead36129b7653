import { describe, expect, it } from "vitest";
import { frameSphere, VIEW_DIRECTION } from "./framing";

describe("frameSphere", () => {
  it("stands back far enough for the sphere to fit the vertical field", () => {
    const f = frameSphere(2, 40, 2, 1);
    // The sphere's tangent cone from the camera has half-angle asin(r / d) = fov / 2.
    expect(Math.asin(2 / f.distance)).toBeCloseTo((20 * Math.PI) / 180, 9);
  });

  it("uses the horizontal field when the view is narrow", () => {
    const narrow = frameSphere(1, 40, 0.5, 1);
    const wide = frameSphere(1, 40, 2, 1);
    expect(narrow.distance).toBeGreaterThan(wide.distance);
  });

  it("keeps the near and far planes around the part at every zoom", () => {
    const f = frameSphere(10, 35, 1.5);
    expect(f.near).toBeGreaterThan(0);
    expect(f.near).toBeLessThan(f.minDistance);
    expect(f.far).toBeGreaterThan(f.maxDistance + 10);
    expect(f.minDistance).toBeLessThan(f.distance);
    expect(f.maxDistance).toBeGreaterThan(f.distance);
  });

  it("survives degenerate input", () => {
    const f = frameSphere(0, 35, Number.NaN);
    expect(Number.isFinite(f.distance)).toBe(true);
    expect(f.distance).toBeGreaterThan(0);
  });
});

describe("VIEW_DIRECTION", () => {
  it("is a unit vector looking down at a z-up part", () => {
    const [x, y, z] = VIEW_DIRECTION;
    expect(Math.hypot(x, y, z)).toBeCloseTo(1, 12);
    expect(z).toBeGreaterThan(0);
  });
});
