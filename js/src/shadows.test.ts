import { BufferAttribute, BufferGeometry, CylinderGeometry, Vector3 } from "three";
import { MeshBVH } from "three-mesh-bvh";
import { describe, expect, it } from "vitest";
import { bendShape, type Closest, dropRegion, type Shape, tangentFrame } from "./shadows";

/** A disc of radius `r`: a centre and `n` rim vertices, fanned. */
function disc(r: number, n: number): Shape {
  const uv = new Float32Array(2 * (n + 1));
  const faces = new Uint32Array(3 * n);
  for (let i = 0; i < n; i++) {
    const a = (2 * Math.PI * i) / n;
    uv[2 + 2 * i] = r * Math.cos(a);
    uv[3 + 2 * i] = r * Math.sin(a);
    faces.set([0, 1 + i, 1 + ((i + 1) % n)], 3 * i);
  }
  return { name: "disc", size: 2 * r, uv, faces };
}

function vertex(p: Float32Array, i: number): [number, number, number] {
  return [p[3 * i] ?? 0, p[3 * i + 1] ?? 0, p[3 * i + 2] ?? 0];
}

function dist(a: readonly number[], b: readonly number[]): number {
  return Math.hypot(
    (a[0] ?? 0) - (b[0] ?? 0),
    (a[1] ?? 0) - (b[1] ?? 0),
    (a[2] ?? 0) - (b[2] ?? 0),
  );
}

/** Nearest points on a mesh, through three-mesh-bvh (what the view uses). */
function closestOn(geometry: BufferGeometry): Closest {
  const bvh = new MeshBVH(geometry);
  const q = new Vector3();
  const hit = { point: new Vector3(), distance: 0, faceIndex: 0 };
  return (x, y, z, out) => {
    bvh.closestPointToPoint(q.set(x, y, z), hit);
    out[0] = hit.point.x;
    out[1] = hit.point.y;
    out[2] = hit.point.z;
  };
}

describe("tangentFrame", () => {
  it("is orthonormal, right-handed, up is world z on a wall, +y on a table", () => {
    const f = tangentFrame([1, 0, 0]);
    expect(f.y[2]).toBeCloseTo(1, 12);
    const cross = [
      f.x[1] * f.y[2] - f.x[2] * f.y[1],
      f.x[2] * f.y[0] - f.x[0] * f.y[2],
      f.x[0] * f.y[1] - f.x[1] * f.y[0],
    ];
    expect(dist(cross, f.n)).toBeLessThan(1e-12);
    expect(tangentFrame([0, 0, 1]).y[1]).toBeCloseTo(1, 12);
  });

  it("turns counter-clockwise seen from outside", () => {
    const f = tangentFrame([0, 0, 1], 90);
    // Seen from +z, x = +x at 0 degrees; 90 degrees later x points along the old y.
    const g = tangentFrame([0, 0, 1], 0);
    expect(dist(f.x, g.y)).toBeLessThan(1e-12);
  });
});

describe("bendShape", () => {
  it("keeps an element's size on a plane", () => {
    const plane: Closest = (x, y, _z, out) => {
      out[0] = x;
      out[1] = y;
      out[2] = 0;
    };
    const shape = disc(2, 24);
    const bent = bendShape(
      shape,
      { center: [3, -1, 0], normal: [0, 0, 1], rotation: 30, scale: 1.5 },
      plane,
    );
    expect(bent.indices).toBe(shape.faces);
    const c = vertex(bent.positions, 0);
    expect(dist(c, [3, -1, 0])).toBeLessThan(1e-6);
    for (let i = 1; i <= 24; i++) {
      expect(dist(vertex(bent.positions, i), c)).toBeCloseTo(3, 5); // radius 2 x scale 1.5
    }
    // Edges keep their lengths too (the plane is developable and flat).
    const a = vertex(bent.positions, 1);
    const b = vertex(bent.positions, 2);
    expect(dist(a, b)).toBeCloseTo(2 * 3 * Math.sin(Math.PI / 24), 5);
  });

  it("stays on a cylinder within 1e-3 and follows it round", () => {
    const r = 15;
    const cylinder = new CylinderGeometry(r, r, 60, 512, 8, true).rotateX(Math.PI / 2);
    const closest = closestOn(cylinder);
    const center: [number, number, number] = [r, 0, 0];
    const bent = bendShape(
      disc(4, 32),
      { center, normal: [1, 0, 0], rotation: 0, scale: 1 },
      closest,
    );
    let far = 0;
    let lowest = Infinity;
    for (let i = 0; i < bent.positions.length / 3; i++) {
      const [x, y] = vertex(bent.positions, i);
      far = Math.max(far, Math.abs(Math.hypot(x, y) - r));
      lowest = Math.min(lowest, x);
    }
    expect(far).toBeLessThan(1e-3);
    // Bent, not flat: the rim's sides curve back from the tangent plane x = r.
    expect(lowest).toBeLessThan(r - 0.4);
  });
});

describe("dropRegion", () => {
  const labels = new Int32Array([5, 5, 7, -1]);
  const mask = new Uint8Array([0, 0, 1, 0]);
  it("is the design's region where the face is in it, else the segment there", () => {
    expect(dropRegion(2, mask, labels)).toEqual({ kind: "region" });
    expect(dropRegion(0, mask, labels)).toEqual({ kind: "label", label: 5 });
    expect(dropRegion(0, null, labels)).toEqual({ kind: "label", label: 5 });
    expect(dropRegion(3, mask, labels)).toBeNull();
    expect(dropRegion(-1, mask, labels)).toBeNull();
    expect(dropRegion(1, null, null)).toBeNull();
  });
});

// Keep the BufferAttribute import used (a plain indexed mesh works as well as a primitive).
describe("closestOn", () => {
  it("works on a hand-made indexed mesh", () => {
    const g = new BufferGeometry();
    g.setAttribute(
      "position",
      new BufferAttribute(new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), 3),
    );
    g.setIndex([0, 1, 2]);
    const out = new Float64Array(3);
    closestOn(g)(0.2, 0.2, 5, out);
    expect(Array.from(out)).toEqual([expect.closeTo(0.2, 6), expect.closeTo(0.2, 6), 0]);
  });
});
