import { describe, expect, it } from "vitest";
import {
  parsePlacements,
  parseReply,
  pickIntent,
  redoIntent,
  removeIntent,
  requestId,
  selectIntent,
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
      { id: 0, point: [1, 2, 3], rotation: 15, scale: 2, element: "circle", shadow: [0, 12] },
    ]);
    expect(out).toEqual([
      { id: 0, point: [1, 2, 3], rotation: 15, scale: 2, element: "circle", shadow: [0, 12] },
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
      { id: 4, point: [0, 0, 0], rotation: 0, scale: 1, element: "", shadow: [0, 0] },
    ]);
    expect(parsePlacements("nope")).toEqual([]);
  });
});
