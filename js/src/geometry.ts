// Geometry for the view: the shaded surface, bounds and shadow draw groups (plain Node
// runs all of it: no WebGL needed).

import { BufferAttribute, BufferGeometry } from "three";
import { toCreasedNormals } from "three/addons/utils/BufferGeometryUtils.js";

/**
 * The surface for drawing: non-indexed triangles with creased normals (three.js
 * `BufferGeometryUtils.toCreasedNormals`): a corner's normal averages the faces around its
 * position within `creaseDeg` of its own, so smooth parts look smooth and sharp edges (a
 * cylinder's rim, a box's corner) stay sharp.
 *
 * Triangle `t` of the output is triangle `t` of the input (`toNonIndexed` keeps face
 * order): the view recovers the kernel's face index from any output vertex index `v` as
 * `Math.floor(v / 3)`.
 */
export function shadedSurface(
  positions: Float32Array,
  indices: Uint32Array,
  creaseDeg = 40,
): BufferGeometry {
  const g = new BufferGeometry();
  g.setAttribute("position", new BufferAttribute(positions, 3));
  g.setIndex(new BufferAttribute(indices, 1));
  const shaded = toCreasedNormals(g, (creaseDeg * Math.PI) / 180);
  if (shaded !== g) g.dispose();
  return shaded;
}

/** The kernel's face index of the triangle that owns vertex `v` of a `creasedTriangles` output. */
export function triangleOfVertex(v: number): number {
  return Math.floor(v / 3);
}

/** A sphere around a set of points: the centre of their box and the farthest distance from it. */
export interface Bounds {
  readonly center: readonly [number, number, number];
  readonly radius: number;
}

export function boundingSphere(positions: Float32Array): Bounds {
  const n = Math.floor(positions.length / 3);
  if (n === 0) return { center: [0, 0, 0], radius: 1 };
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) {
    for (let d = 0; d < 3; d++) {
      const x = positions[3 * i + d] ?? 0;
      if (x < (lo[d] ?? 0)) lo[d] = x;
      if (x > (hi[d] ?? 0)) hi[d] = x;
    }
  }
  const center: [number, number, number] = [0, 0, 0];
  for (let d = 0; d < 3; d++) center[d] = ((lo[d] ?? 0) + (hi[d] ?? 0)) / 2;
  let r2 = 0;
  for (let i = 0; i < n; i++) {
    const dx = (positions[3 * i] ?? 0) - center[0];
    const dy = (positions[3 * i + 1] ?? 0) - center[1];
    const dz = (positions[3 * i + 2] ?? 0) - center[2];
    r2 = Math.max(r2, dx * dx + dy * dy + dz * dz);
  }
  const radius = Math.sqrt(r2);
  return { center, radius: radius > 0 ? radius : 1 };
}

/** A BufferGeometry draw group, in index units (three triangles' worth per face = 3). */
export interface DrawGroup {
  readonly start: number;
  readonly count: number;
  readonly materialIndex: number;
}

/** Material 0 draws every shadow, material 1 the selected placement's. */
export const SHADOW_MATERIAL = 0;
export const SELECTED_MATERIAL = 1;

/**
 * Draw groups for the merged shadow mesh: everything with the plain shadow material except
 * the selected placement's face range `[first, first + count)`, which is highlighted. A
 * range that does not fit the mesh is ignored rather than trusted.
 */
export function shadowGroups(
  faceCount: number,
  selectedRange: readonly [number, number] | null,
): DrawGroup[] {
  const total = faceCount * 3;
  if (total === 0) return [];
  if (selectedRange === null) return [{ start: 0, count: total, materialIndex: SHADOW_MATERIAL }];
  const [first, count] = selectedRange;
  const valid =
    Number.isInteger(first) &&
    Number.isInteger(count) &&
    first >= 0 &&
    count > 0 &&
    first + count <= faceCount;
  if (!valid) return [{ start: 0, count: total, materialIndex: SHADOW_MATERIAL }];
  const groups: DrawGroup[] = [];
  if (first > 0) groups.push({ start: 0, count: first * 3, materialIndex: SHADOW_MATERIAL });
  groups.push({ start: first * 3, count: count * 3, materialIndex: SELECTED_MATERIAL });
  const end = (first + count) * 3;
  if (end < total) groups.push({ start: end, count: total - end, materialIndex: SHADOW_MATERIAL });
  return groups;
}
