// Pure geometry for the view: shading normals, bounds and shadow draw groups. Kept free of
// three.js so that it can be tested in plain Node.

/** Non-indexed triangles ready for a BufferGeometry: 9 floats per triangle in each array. */
export interface ShadedTriangles {
  readonly positions: Float32Array;
  readonly normals: Float32Array;
}

/**
 * Expands an indexed mesh into per-corner positions and normals. A corner's normal is the
 * area-weighted average of the normals of the faces around its vertex that are within
 * `creaseDeg` of its own face, so smooth parts look smooth and sharp edges (a cylinder's
 * rim, a box's corner) stay sharp, without welding or hashing positions.
 *
 * Triangle `t` of the output is triangle `t` of the input: the view recovers the kernel's
 * face index from any output vertex index `v` as `Math.floor(v / 3)`.
 */
export function creasedTriangles(
  positions: Float32Array,
  indices: Uint32Array,
  creaseDeg = 40,
): ShadedTriangles {
  const faceCount = Math.floor(indices.length / 3);
  const vertexCount = Math.floor(positions.length / 3);
  const cosCrease = Math.cos((creaseDeg * Math.PI) / 180);

  // Face normals: `weighted` has length 2 * area, `unit` is normalised (zero if degenerate).
  const weighted = new Float64Array(faceCount * 3);
  const unit = new Float64Array(faceCount * 3);
  for (let f = 0; f < faceCount; f++) {
    const a = 3 * (indices[3 * f] ?? 0);
    const b = 3 * (indices[3 * f + 1] ?? 0);
    const c = 3 * (indices[3 * f + 2] ?? 0);
    const ax = positions[a] ?? 0;
    const ay = positions[a + 1] ?? 0;
    const az = positions[a + 2] ?? 0;
    const ux = (positions[b] ?? 0) - ax;
    const uy = (positions[b + 1] ?? 0) - ay;
    const uz = (positions[b + 2] ?? 0) - az;
    const vx = (positions[c] ?? 0) - ax;
    const vy = (positions[c + 1] ?? 0) - ay;
    const vz = (positions[c + 2] ?? 0) - az;
    const nx = uy * vz - uz * vy;
    const ny = uz * vx - ux * vz;
    const nz = ux * vy - uy * vx;
    const len = Math.hypot(nx, ny, nz);
    weighted[3 * f] = nx;
    weighted[3 * f + 1] = ny;
    weighted[3 * f + 2] = nz;
    if (len > 0) {
      unit[3 * f] = nx / len;
      unit[3 * f + 1] = ny / len;
      unit[3 * f + 2] = nz / len;
    }
  }

  // Vertex -> incident faces, in compressed sparse row form.
  const start = new Uint32Array(vertexCount + 1);
  for (let i = 0; i < faceCount * 3; i++) {
    const v = indices[i] ?? 0;
    start[v + 1] = (start[v + 1] ?? 0) + 1;
  }
  for (let v = 0; v < vertexCount; v++) start[v + 1] = (start[v + 1] ?? 0) + (start[v] ?? 0);
  const fill = start.slice(0, vertexCount);
  const incident = new Uint32Array(faceCount * 3);
  for (let i = 0; i < faceCount * 3; i++) {
    const v = indices[i] ?? 0;
    const slot = fill[v] ?? 0;
    incident[slot] = Math.floor(i / 3);
    fill[v] = slot + 1;
  }

  const outPositions = new Float32Array(faceCount * 9);
  const outNormals = new Float32Array(faceCount * 9);
  for (let f = 0; f < faceCount; f++) {
    const fx = unit[3 * f] ?? 0;
    const fy = unit[3 * f + 1] ?? 0;
    const fz = unit[3 * f + 2] ?? 0;
    for (let k = 0; k < 3; k++) {
      const v = indices[3 * f + k] ?? 0;
      let sx = 0;
      let sy = 0;
      let sz = 0;
      for (let j = start[v] ?? 0, end = start[v + 1] ?? 0; j < end; j++) {
        const g = incident[j] ?? 0;
        const dot =
          fx * (unit[3 * g] ?? 0) + fy * (unit[3 * g + 1] ?? 0) + fz * (unit[3 * g + 2] ?? 0);
        if (g === f || dot >= cosCrease) {
          sx += weighted[3 * g] ?? 0;
          sy += weighted[3 * g + 1] ?? 0;
          sz += weighted[3 * g + 2] ?? 0;
        }
      }
      let len = Math.hypot(sx, sy, sz);
      if (len === 0) {
        // Degenerate face with no usable neighbour: any unit vector is as good as another.
        sx = fx;
        sy = fy;
        sz = fz === 0 && fx === 0 && fy === 0 ? 1 : fz;
        len = Math.hypot(sx, sy, sz);
      }
      const o = 9 * f + 3 * k;
      outPositions[o] = positions[3 * v] ?? 0;
      outPositions[o + 1] = positions[3 * v + 1] ?? 0;
      outPositions[o + 2] = positions[3 * v + 2] ?? 0;
      outNormals[o] = sx / len;
      outNormals[o + 1] = sy / len;
      outNormals[o + 2] = sz / len;
    }
  }
  return { positions: outPositions, normals: outNormals };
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
