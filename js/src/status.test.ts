import { describe, expect, it } from "vitest";
import { statusText } from "./status";

describe("statusText", () => {
  it("counts placements and operations with the right plurals", () => {
    expect(statusText({ placements: 1, selected: 0, operations: 1, pending: 0 })).toBe(
      "1 placement · #0 selected · 1 operation",
    );
    expect(statusText({ placements: 3, selected: -1, operations: 5, pending: 0 })).toBe(
      "3 placements · none selected · 5 operations",
    );
  });

  it("hints at the first step and shows work in flight", () => {
    expect(statusText({ placements: 0, selected: -1, operations: 0, pending: 0 })).toContain(
      "click the surface",
    );
    expect(statusText({ placements: 0, selected: -1, operations: 0, pending: 2 })).toContain(
      "working…",
    );
  });
});
