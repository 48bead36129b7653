import { describe, expect, it } from "vitest";
import {
  acceptIntent,
  cycleIntent,
  dropIntent,
  growIntent,
  MAX_STROKE_POINTS,
  moveIntent,
  parsePattern,
  parsePlacements,
  parseReply,
  parseSuggestions,
  parseTexture,
  pasteIntent,
  pickIntent,
  redoIntent,
  regionIntent,
  rejectIntent,
  removeIntent,
  requestId,
  selectIntent,
  strokeIntent,
  textureIntent,
  undoIntent,
} from "./protocol";

describe("intents", () => {
  it("builds a pick with a copied point and the given id", () => {
    const point = [1, 2.5, -3] as const;
    const intent = pickIntent(point, 7, "abc");
    expect(intent).toEqual({ type: "pick", id: "abc", point: [1, 2.5, -3], face: 7 });
    expect(JSON.parse(JSON.stringify(intent))).toEqual(intent);
  });

  it("refuses picks the kernel would refuse", () => {
    expect(() => pickIntent([Number.NaN, 0, 0], 0)).toThrow(RangeError);
    expect(() => pickIntent([0, Number.POSITIVE_INFINITY, 0], 0)).toThrow(/finite/);
    expect(() => pickIntent([0, 0, 0], -1)).toThrow(/face index/);
    expect(() => pickIntent([0, 0, 0], 1.5)).toThrow(/face index/);
  });

  it("builds undo, redo, remove and select", () => {
    expect(undoIntent("u")).toEqual({ type: "undo", id: "u" });
    expect(redoIntent("r")).toEqual({ type: "redo", id: "r" });
    expect(removeIntent(3, "d")).toEqual({ type: "remove", id: "d", target: 3 });
    expect(selectIntent(null, "s")).toEqual({ type: "select", id: "s", target: null });
    expect(selectIntent(4, "s")).toEqual({ type: "select", id: "s", target: 4 });
    expect(() => removeIntent(-1)).toThrow(RangeError);
    expect(() => selectIntent(0.5)).toThrow(RangeError);
  });

  it("gives every intent a fresh id", () => {
    const ids = new Set(Array.from({ length: 100 }, () => requestId()));
    expect(ids.size).toBe(100);
    expect(undoIntent().id).not.toBe(undoIntent().id);
  });
});

describe("parseReply", () => {
  it("reads acks and errors", () => {
    expect(parseReply({ type: "ack", id: "1", message: "placed #0" })).toEqual({
      type: "ack",
      id: "1",
      message: "placed #0",
    });
    expect(parseReply({ type: "error", id: "2" })).toEqual({ type: "error", id: "2", message: "" });
  });

  it("ignores anything else", () => {
    for (const msg of [null, 3, "ack", [], { type: "ack" }, { type: "state", id: "1" }]) {
      expect(parseReply(msg)).toBeNull();
    }
  });
});

describe("parsePlacements", () => {
  it("reads well-formed summaries", () => {
    const out = parsePlacements([
      {
        id: 0,
        point: [1, 2, 3],
        normal: [0, 1, 0],
        rotation: 15,
        scale: 2,
        element: "circle",
        shape: 1,
        shadow: [0, 12],
      },
    ]);
    expect(out).toEqual([
      {
        id: 0,
        point: [1, 2, 3],
        normal: [0, 1, 0],
        rotation: 15,
        scale: 2,
        element: "circle",
        shape: 1,
        shadow: [0, 12],
      },
    ]);
  });

  it("drops malformed entries and defaults optional fields", () => {
    const out = parsePlacements([
      null,
      { id: "1", point: [0, 0, 0] },
      { id: 2, point: [0, 0] },
      { id: 3, point: [0, Number.NaN, 0] },
      { id: 4, point: [0, 0, 0] },
    ]);
    expect(out).toEqual([
      {
        id: 4,
        point: [0, 0, 0],
        normal: [0, 0, 1],
        rotation: 0,
        scale: 1,
        element: "",
        shape: -1,
        shadow: [0, 0],
      },
    ]);
    expect(parsePlacements("nope")).toEqual([]);
  });
});

describe("pattern intents", () => {
  it("builds accept, reject, cycle and region", () => {
    expect(acceptIntent(2, "a")).toEqual({ type: "accept", id: "a", index: 2 });
    expect(rejectIntent("r")).toEqual({ type: "reject", id: "r" });
    expect(cycleIntent(-1, "c")).toEqual({ type: "cycle", id: "c", step: -1 });
    expect(cycleIntent(1, "c")).toEqual({ type: "cycle", id: "c", step: 1 });
    expect(regionIntent([1, 2, 3], 4, "g")).toEqual({
      type: "region",
      id: "g",
      point: [1, 2, 3],
      face: 4,
    });
  });

  it("refuses what the kernel would refuse", () => {
    expect(() => acceptIntent(-1)).toThrow(RangeError);
    expect(() => acceptIntent(0.5)).toThrow(/suggestion index/);
    expect(() => cycleIntent(2 as 1)).toThrow(/-1 or 1/);
    expect(() => regionIntent([0, Number.NaN, 0], 0)).toThrow(/region point/);
    expect(() => regionIntent([0, 0, 0], -2)).toThrow(/region face/);
  });
});

describe("parseSuggestions", () => {
  it("reads well-formed summaries and drops the rest", () => {
    const out = parseSuggestions([
      { index: 0, label: "grid 7 x 5, 4.0 mm", kind: "grid", count: 35 },
      { index: "1", label: "x" },
      null,
      { index: 2, label: 5, count: -1 },
    ]);
    expect(out).toEqual([
      { index: 0, label: "grid 7 x 5, 4.0 mm", kind: "grid", count: 35 },
      { index: 2, label: "", kind: "", count: 0 },
    ]);
    expect(parseSuggestions("nope")).toEqual([]);
  });
});

describe("workflow intents", () => {
  it("builds drop, paste and move with checked values", () => {
    expect(dropIntent("circle", [1, 2, 3], 4, "d")).toEqual({
      type: "drop",
      id: "d",
      element: "circle",
      point: [1, 2, 3],
      face: 4,
    });
    expect(pasteIntent(7, [1, 2, 3], 4, "p")).toMatchObject({ type: "paste", source: 7, face: 4 });
    expect(moveIntent(3, { rotation: 45 }, "m")).toEqual({
      type: "move",
      id: "m",
      target: 3,
      rotation: 45,
    });
    expect(moveIntent(3, { at: { point: [0, 0, 1], face: 2 } }, "m")).toEqual({
      type: "move",
      id: "m",
      target: 3,
      point: [0, 0, 1],
      face: 2,
    });
    expect(() => moveIntent(3, { scale: 0 })).toThrow(RangeError);
    expect(() => moveIntent(-1, { scale: 1 })).toThrow(RangeError);
    expect(() => dropIntent("circle", [1, Number.NaN, 3], 4)).toThrow(RangeError);
    expect(() => growIntent(0)).toThrow(RangeError);
    expect(() => textureIntent("deboss", -1)).toThrow(RangeError);
    expect(textureIntent("deboss", 0.5, "selection", "t")).toEqual({
      type: "texture",
      id: "t",
      kind: "deboss",
      amount: 0.5,
      target: "selection",
    });
  });

  it("reads the accepted pattern, or null", () => {
    const p = parsePattern({
      label: "grid 16 x 7, 5.9 x 7.8 mm",
      kind: "grid",
      spacing: 5.9,
      spacing_v: 7.8,
      count: null,
      rotation: 0,
      scale: 1,
      fill: "clip",
      element: "circle",
      placements: 112,
    });
    expect(p).toMatchObject({ kind: "grid", spacingV: 7.8, count: null, fill: "clip" });
    expect(parsePattern(null)).toBeNull();
    expect(parsePattern({ kind: "row", spacing: "x" })).toBeNull();
  });
});

describe("strokeIntent", () => {
  const hits = (n: number) =>
    Array.from({ length: n }, (_, i) => ({ point: [i, 0, 0] as const, face: i }));

  it("keeps a short stroke whole, in order", () => {
    const s = strokeIntent(hits(5), "s");
    expect(s).toEqual({
      type: "stroke",
      id: "s",
      points: [
        [0, 0, 0],
        [1, 0, 0],
        [2, 0, 0],
        [3, 0, 0],
        [4, 0, 0],
      ],
      faces: [0, 1, 2, 3, 4],
    });
  });

  it("thins a long stroke evenly to the kernel's limit, keeping both ends", () => {
    const s = strokeIntent(hits(5000));
    if (s.type !== "stroke") throw new Error("not a stroke");
    expect(s.points).toHaveLength(MAX_STROKE_POINTS);
    expect(s.faces[0]).toBe(0);
    expect(s.faces.at(-1)).toBe(4999);
    const gaps = s.faces.slice(1).map((f, i) => f - (s.faces[i] ?? 0));
    expect(Math.max(...gaps) - Math.min(...gaps)).toBeLessThanOrEqual(1);
  });

  it("refuses a stroke of one point or a non-finite point", () => {
    expect(() => strokeIntent(hits(1))).toThrow(RangeError);
    expect(() => strokeIntent([{ point: [0, Number.NaN, 0], face: 0 }, ...hits(2)])).toThrow(
      RangeError,
    );
  });
});

describe("parseTexture", () => {
  const bump = { kind: "bump", amount_name: "height", amount: 0.6 };
  const deboss = { kind: "deboss", amount_name: "depth", amount: 0.4 };

  it("reads the selection's texture, its target and every target's texture", () => {
    const t = parseTexture({
      ...deboss,
      target: "selection",
      targets: { all: bump, selection: deboss, pattern: null },
    });
    expect(t).toEqual({
      kind: "deboss",
      amount: 0.4,
      target: "selection",
      targets: {
        all: { kind: "bump", amount: 0.6 },
        selection: { kind: "deboss", amount: 0.4 },
        pattern: null,
      },
    });
  });

  it("falls back to all for a target that is unknown or has no texture", () => {
    const targets = { all: bump, selection: null, pattern: null };
    expect(parseTexture({ ...bump, target: "pattern", targets }).target).toBe("all");
    expect(parseTexture({ ...bump, target: "everything", targets }).target).toBe("all");
    const bad = {
      all: bump,
      selection: { kind: "emboss", amount: 1 },
      pattern: { ...bump, amount: -1 },
    };
    expect(parseTexture({ ...bump, target: "selection", targets: bad }).targets).toEqual({
      all: { kind: "bump", amount: 0.6 },
      selection: null,
      pattern: null,
    });
  });

  it("reads a trait with no targets (widget state saved before them) as one texture for all", () => {
    expect(parseTexture({ kind: "hollow", amount: 0.5 })).toEqual({
      kind: "hollow",
      amount: 0.5,
      target: "all",
      targets: { all: { kind: "hollow", amount: 0.5 }, selection: null, pattern: null },
    });
    expect(parseTexture(null).targets.all).toEqual({ kind: "bump", amount: 0.6 });
  });
});
