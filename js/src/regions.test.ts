import { describe, expect, it } from "vitest";
import { DecodeError } from "./buffers";
import {
  decodeLabels,
  decodeMask,
  type FacePalette,
  type FaceState,
  faceColor,
  faceColors,
  facesByLabel,
  labelAt,
  paintFaces,
} from "./regions";

const PALETTE: FacePalette = {
  base: [0.5, 0.5, 0.5],
  region: [0, 0, 1],
  hover: [0, 1, 0],
  hoverRegion: [0, 1, 1],
};

function colorOf(colors: Float32Array, face: number): number[] {
  const c = Array.from(colors.slice(9 * face, 9 * face + 9));
  // Every corner of a face has the face's colour.
  expect(c.slice(3, 6)).toEqual(c.slice(0, 3));
  expect(c.slice(6, 9)).toEqual(c.slice(0, 3));
  return c.slice(0, 3);
}

describe("decoding", () => {
  it("reads labels and masks at a DataView's own offset", () => {
    const buffer = new ArrayBuffer(4 + 3 * 4);
    new Int32Array(buffer, 4, 3).set([2, -1, 7]);
    expect(Array.from(decodeLabels(new DataView(buffer, 4, 12), 3) ?? [])).toEqual([2, -1, 7]);
    const bytes = new Uint8Array([9, 1, 0, 1]);
    expect(Array.from(decodeMask(new DataView(bytes.buffer, 1, 3), 3) ?? [])).toEqual([1, 0, 1]);
  });

  it("treats empty traits as absent and wrong lengths as errors", () => {
    expect(decodeLabels(new DataView(new ArrayBuffer(0)), 5)).toBeNull();
    expect(decodeLabels(null, 5)).toBeNull();
    expect(decodeMask(undefined, 5)).toBeNull();
    expect(() => decodeLabels(new Int32Array(4), 5)).toThrow(DecodeError);
    expect(() => decodeLabels(new Uint8Array(6), 5)).toThrow(/4-byte/);
    expect(() => decodeMask(new Uint8Array(4), 5)).toThrow(/4 values for a surface of 5/);
  });
});

describe("labels", () => {
  it("finds the label under a face, ignoring negative labels and bad faces", () => {
    const labels = Int32Array.from([3, 3, -1, 0]);
    expect(labelAt(labels, 0)).toBe(3);
    expect(labelAt(labels, 3)).toBe(0);
    expect(labelAt(labels, 2)).toBeNull();
    expect(labelAt(labels, 4)).toBeNull();
    expect(labelAt(labels, -1)).toBeNull();
    expect(labelAt(labels, 1.5)).toBeNull();
    expect(labelAt(null, 0)).toBeNull();
  });

  it("groups faces by label", () => {
    const groups = facesByLabel(Int32Array.from([1, 0, 1, -1, 5, 1]));
    expect([...groups.keys()].sort()).toEqual([0, 1, 5]);
    expect(Array.from(groups.get(1) ?? [])).toEqual([0, 2, 5]);
    expect(Array.from(groups.get(0) ?? [])).toEqual([1]);
    expect(Array.from(groups.get(5) ?? [])).toEqual([4]);
  });
});

describe("face colours", () => {
  const labels = Int32Array.from([0, 0, 1, 1, 2]);
  const mask = Uint8Array.from([0, 1, 1, 0, 0]);

  it("colours the region, the hovered candidate and both", () => {
    const state: FaceState = { mask, labels, hover: 1 };
    const colors = faceColors(5, state, PALETTE);
    expect(colors.length).toBe(45);
    expect(colorOf(colors, 0)).toEqual([0.5, 0.5, 0.5]);
    expect(colorOf(colors, 1)).toEqual([0, 0, 1]);
    expect(colorOf(colors, 2)).toEqual([0, 1, 1]);
    expect(colorOf(colors, 3)).toEqual([0, 1, 0]);
    expect(colorOf(colors, 4)).toEqual([0.5, 0.5, 0.5]);
  });

  it("is the base colour everywhere without a region or a hover", () => {
    const colors = faceColors(3, { mask: null, labels: null, hover: null }, PALETTE);
    for (let f = 0; f < 3; f++) expect(colorOf(colors, f)).toEqual([0.5, 0.5, 0.5]);
    expect(faceColor(0, { mask: null, labels, hover: 0 }, PALETTE)).toEqual([0, 1, 0]);
    expect(faceColor(0, { mask: null, labels: null, hover: 0 }, PALETTE)).toEqual([0.5, 0.5, 0.5]);
  });

  it("repaints only the faces asked for, when the hover moves", () => {
    const colors = faceColors(5, { mask, labels, hover: 0 }, PALETTE);
    const groups = facesByLabel(labels);
    const moved: FaceState = { mask, labels, hover: 2 };
    paintFaces(colors, moved, PALETTE, groups.get(0));
    paintFaces(colors, moved, PALETTE, groups.get(2));
    expect(Array.from(colors)).toEqual(Array.from(faceColors(5, moved, PALETTE)));
    // Out-of-range faces are ignored rather than written past the end.
    paintFaces(colors, moved, PALETTE, [7, -1]);
    expect(colors.length).toBe(45);
  });
});
