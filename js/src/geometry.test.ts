import { describe, expect, it } from "vitest";
import {
  boundingSphere,
  SELECTED_MATERIAL,
  SHADOW_MATERIAL,
  shadedSurface,
  shadowGroups,
  triangleOfVertex,
} from "./geometry";

// A unit cube: 8 vertices, 12 outward triangles.
const cubePositions = new Float32Array([
  0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1,
]);
const cubeFaces = new Uint32Array([
  0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4,
  3, 4, 7,
]);

function normalAt(normals: Float32Array, corner: number): number[] {
  return [normals[3 * corner] ?? 0, normals[3 * corner + 1] ?? 0, normals[3 * corner + 2] ?? 0];
}

/** The shaded surface's arrays (what the GPU gets). */
function creasedTriangles(p: Float32Array, f: Uint32Array, deg = 40) {
  const g = shadedSurface(p, f, deg);
  const positions = g.getAttribute("position")?.array as Float32Array;
  const normals = g.getAttribute("normal")?.array as Float32Array;
  return { positions, normals };
}

describe("shadedSurface (three.js toCreasedNormals)", () => {
  it("keeps a cube's faces flat: every corner normal is its face normal", () => {
    const { positions, normals } = creasedTriangles(cubePositions, cubeFaces, 40);
    expect(positions.length).toBe(12 * 9);
    // Triangle 0 is the bottom (-z), triangle 2 the top (+z).
    for (let k = 0; k < 3; k++) {
      expect(normalAt(normals, k)).toEqual([0, 0, -1]);
      expect(normalAt(normals, 6 + k)).toEqual([0, 0, 1]);
    }
  });

  it("smooths across edges under the crease angle", () => {
    // Two triangles folded by ~11 degrees along the shared edge 1-2.
    const p = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0.2]);
    const f = new Uint32Array([0, 1, 2, 1, 3, 2]);
    const { normals } = creasedTriangles(p, f, 40);
    // Corner 1 of triangle 0 (vertex 1) and corner 0 of triangle 1 (vertex 1) agree.
    const a = normalAt(normals, 1);
    const b = normalAt(normals, 3);
    for (let d = 0; d < 3; d++) expect(a[d]).toBeCloseTo(b[d] ?? 0, 6);
    // ...and the lone corner (vertex 0) keeps its face normal.
    expect(normalAt(normals, 0)).toEqual([0, 0, 1]);
  });

  it("expands triangles in order, positions copied from the indexed mesh", () => {
    const { positions } = creasedTriangles(cubePositions, cubeFaces);
    // Output corner 3 * t + k is vertex cubeFaces[3 * t + k].
    for (let i = 0; i < cubeFaces.length; i++) {
      const v = cubeFaces[i] ?? 0;
      expect(triangleOfVertex(i)).toBe(Math.floor(i / 3));
      for (let d = 0; d < 3; d++) expect(positions[3 * i + d]).toBe(cubePositions[3 * v + d]);
    }
  });

  it("gives degenerate (zero-area, so invisible) triangles finite normals, never NaN", () => {
    const p = new Float32Array([0, 0, 0, 1, 0, 0, 2, 0, 0]);
    const { normals } = creasedTriangles(p, new Uint32Array([0, 1, 2]));
    for (const x of normals) expect(Number.isFinite(x)).toBe(true);
  });

  it("handles an empty mesh", () => {
    const out = creasedTriangles(new Float32Array(0), new Uint32Array(0));
    expect(out.positions.length).toBe(0);
  });
});

describe("boundingSphere", () => {
  it("centres on the box and reaches the farthest point", () => {
    const { center, radius } = boundingSphere(cubePositions);
    expect(center).toEqual([0.5, 0.5, 0.5]);
    expect(radius).toBeCloseTo(Math.sqrt(3) / 2, 6);
  });

  it("falls back to a unit sphere for no points or one point", () => {
    expect(boundingSphere(new Float32Array(0)).radius).toBe(1);
    expect(boundingSphere(new Float32Array([2, 2, 2])).radius).toBe(1);
  });
});

describe("shadowGroups", () => {
  it("draws everything plain when nothing is selected", () => {
    expect(shadowGroups(10, null)).toEqual([
      { start: 0, count: 30, materialIndex: SHADOW_MATERIAL },
    ]);
    expect(shadowGroups(0, null)).toEqual([]);
  });

  it("highlights the selected range and keeps the rest plain", () => {
    expect(shadowGroups(10, [4, 3])).toEqual([
      { start: 0, count: 12, materialIndex: SHADOW_MATERIAL },
      { start: 12, count: 9, materialIndex: SELECTED_MATERIAL },
      { start: 21, count: 9, materialIndex: SHADOW_MATERIAL },
    ]);
    expect(shadowGroups(3, [0, 3])).toEqual([
      { start: 0, count: 9, materialIndex: SELECTED_MATERIAL },
    ]);
  });

  it("ignores a range that does not fit", () => {
    const plain = [{ start: 0, count: 15, materialIndex: SHADOW_MATERIAL }];
    expect(shadowGroups(5, [4, 3])).toEqual(plain);
    expect(shadowGroups(5, [-1, 2])).toEqual(plain);
    expect(shadowGroups(5, [1.5, 2])).toEqual(plain);
    expect(shadowGroups(5, [2, 0])).toEqual(plain);
  });
});
