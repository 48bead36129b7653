import { describe, expect, it } from "vitest";
import { alternativesText, patternText, statusText, suggestionText } from "./status";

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

describe("suggestionText", () => {
  const grid = { label: "grid 7 x 5, 4.0 mm", kind: "grid", count: 35 };
  const row = { label: "row of 12, 3.0 mm", kind: "row", count: 12 };

  it("names the suggestion shown, which of how many, and the keys", () => {
    expect(suggestionText([grid, row, row], 0)).toBe(
      "grid 7 x 5, 4.0 mm  (1/3)  Tab accept · Esc reject · [ ] cycle",
    );
    expect(suggestionText([grid, row], 1)).toBe(
      "row of 12, 3.0 mm  (2/2)  Tab accept · Esc reject · [ ] cycle",
    );
  });

  it("leaves out cycling when there is one suggestion, and labels unnamed ones", () => {
    expect(suggestionText([grid], 0)).toBe("grid 7 x 5, 4.0 mm  (1/1)  Tab accept · Esc reject");
    expect(suggestionText([{ label: "", kind: "row", count: 1 }], 0)).toContain("row of 1 element");
  });

  it("says when there is nothing to show", () => {
    expect(suggestionText([], -1)).toContain("no suggested pattern");
    expect(suggestionText([grid, row], -1)).toBe("2 suggested patterns");
    expect(suggestionText([grid], 5)).toBe("1 suggested pattern");
  });
});

describe("alternativesText and patternText", () => {
  const grid = { label: "grid 7 x 5, 4.0 mm", kind: "grid", count: 35 };
  const row = { label: "row of 12, 3.0 mm", kind: "row", count: 12 };

  it("lists the suggestions not shown", () => {
    expect(alternativesText([grid, row], 0)).toBe("also: row of 12, 3.0 mm");
    expect(alternativesText([grid, row], 1)).toBe("also: grid 7 x 5, 4.0 mm");
    expect(alternativesText([grid], 0)).toBe("");
  });

  it("names the accepted pattern and says where to adjust it", () => {
    expect(patternText({ label: "grid 19 x 11, 5.0 mm", placements: 209 })).toBe(
      "accepted grid 19 x 11, 5.0 mm (209 placements) — adjust in the panel",
    );
    expect(patternText(null)).toBe("");
  });
});
