import { describe, expect, it } from "vitest";
import { parsePalette, parseShape, parseShapes } from "./palette";

function bytes(a: Float32Array | Uint32Array): DataView {
  return new DataView(a.buffer, a.byteOffset, a.byteLength);
}

const square = {
  name: "square",
  size: 2,
  uv: bytes(new Float32Array([-1, -1, 1, -1, 1, 1, -1, 1])),
  faces: bytes(new Uint32Array([0, 1, 2, 0, 2, 3])),
  outline: bytes(new Float32Array([-1, -1, 1, -1, 1, 1, -1, 1])),
  rings: [4],
};

describe("parseShape", () => {
  it("reads the kernel's binary arrays", () => {
    const s = parseShape(square);
    expect(s.name).toBe("square");
    expect(Array.from(s.faces)).toEqual([0, 1, 2, 0, 2, 3]);
    expect(s.rings).toHaveLength(1);
    expect(Array.from(s.rings[0] ?? [])).toEqual([-1, -1, 1, -1, 1, 1, -1, 1]);
  });

  it("refuses triangles naming missing vertices and rings that do not fit", () => {
    expect(() => parseShape({ ...square, faces: bytes(new Uint32Array([0, 1, 9])) })).toThrow(
      /names vertex 9 of 4/,
    );
    expect(() => parseShape({ ...square, rings: [5] })).toThrow(/ring lengths/);
    expect(() => parseShape({ ...square, uv: bytes(new Float32Array([0, Number.NaN])) })).toThrow(
      /names vertex|not finite/,
    );
  });

  it("keeps a bad entry's place as an empty shape, so indices stay right", () => {
    const shapes = parseShapes([{ ...square, rings: [7] }, square]);
    expect(shapes.map((s) => s.faces.length)).toEqual([0, 6]);
  });
});

describe("parsePalette", () => {
  it("keeps entries whose shape exists", () => {
    const entries = parsePalette(
      [
        { name: "a", shape: 0 },
        { name: "b", shape: 3 },
        { name: 5, shape: 0 },
        { name: "c", shape: 1 },
      ],
      2,
    );
    expect(entries).toEqual([
      { name: "a", shape: 0 },
      { name: "c", shape: 1 },
    ]);
    expect(parsePalette(null, 2)).toEqual([]);
  });
});
