// Browser-side shadows: an element's triangulation bent onto the surface under the cursor,
// redrawn at display rate while a palette element or a placement is dragged, turned or
// scaled. The kernel's exact shadow (geodesic exponential map) replaces it once the
// gesture ends; this one only has to look right and stay on the surface.
//
// Each vertex of the element's triangulation is laid in the tangent plane at the hit
// point (the same axes as `Surface.tangent_frame` in Python) and snapped to the nearest
// surface point. Pure: the nearest-point query is passed in (three-mesh-bvh's
// `closestPointToPoint` in the view, an analytic surface in tests).

export type Vec3 = readonly [number, number, number];

/** An element in its own plane: vertices (u, v) in mm and triangles. */
export interface Shape {
  readonly name: string;
  /** Larger extent of the element, mm. */
  readonly size: number;
  /** 2 floats per vertex. */
  readonly uv: Float32Array;
  /** 3 vertex indices per triangle. */
  readonly faces: Uint32Array;
}

export interface Frame {
  readonly x: Vec3;
  readonly y: Vec3;
  readonly n: Vec3;
}

function normalise(v: Vec3): Vec3 {
  const len = Math.hypot(v[0], v[1], v[2]);
  return len > 0 ? [v[0] / len, v[1] / len, v[2] / len] : [0, 0, 1];
}

function cross(a: Vec3, b: Vec3): Vec3 {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

/**
 * An element's axes at a surface point with unit normal `normal`: "up" (+y) is world +Z
 * projected into the tangent plane (world +Y where the surface faces up or down), turned
 * by `rotationDeg` counter-clockwise seen from outside. Matches `Surface.tangent_frame`.
 */
export function tangentFrame(normal: Vec3, rotationDeg = 0): Frame {
  const n = normalise(normal);
  const ref: Vec3 = Math.abs(n[2]) > 0.99 ? [0, 1, 0] : [0, 0, 1];
  const d = ref[0] * n[0] + ref[1] * n[1] + ref[2] * n[2];
  let y = normalise([ref[0] - d * n[0], ref[1] - d * n[1], ref[2] - d * n[2]]);
  let x = cross(y, n);
  if (rotationDeg !== 0) {
    const a = (rotationDeg * Math.PI) / 180;
    const c = Math.cos(a);
    const s = Math.sin(a);
    const nx: Vec3 = [c * x[0] + s * y[0], c * x[1] + s * y[1], c * x[2] + s * y[2]];
    const ny: Vec3 = [-s * x[0] + c * y[0], -s * x[1] + c * y[1], -s * x[2] + c * y[2]];
    x = nx;
    y = ny;
  }
  return { x, y, n };
}

/** Writes the surface point nearest to (x, y, z) into `out` (3 numbers). */
export type Closest = (x: number, y: number, z: number, out: Float64Array) => void;

export interface Pose {
  readonly center: Vec3;
  readonly normal: Vec3;
  readonly rotation: number;
  readonly scale: number;
}

export interface BentShadow {
  /** 3 floats per vertex. */
  readonly positions: Float32Array;
  readonly indices: Uint32Array;
}

/**
 * The element `shape` bent onto the surface at `pose`: every (u, v) goes to
 * `center + scale * (u x + v y)` in the tangent frame, then to the nearest surface point.
 * The triangles are the shape's own. O(vertices) nearest-point queries.
 */
export function bendShape(shape: Shape, pose: Pose, closest: Closest): BentShadow {
  const { x, y } = tangentFrame(pose.normal, pose.rotation);
  const [cx, cy, cz] = pose.center;
  const k = pose.scale;
  const n = Math.floor(shape.uv.length / 2);
  const positions = new Float32Array(3 * n);
  const out = new Float64Array(3);
  for (let i = 0; i < n; i++) {
    const u = (shape.uv[2 * i] ?? 0) * k;
    const v = (shape.uv[2 * i + 1] ?? 0) * k;
    closest(cx + u * x[0] + v * y[0], cy + u * x[1] + v * y[1], cz + u * x[2] + v * y[2], out);
    positions[3 * i] = out[0] ?? 0;
    positions[3 * i + 1] = out[1] ?? 0;
    positions[3 * i + 2] = out[2] ?? 0;
  }
  return { positions, indices: shape.faces };
}

/**
 * The faces a drop at `face` would fill: the design's region if the face is in it (a
 * placement there keeps the region), otherwise the candidate region (segment) there,
 * which `place` infers. `null` when neither is known.
 */
export function dropRegion(
  face: number,
  mask: Uint8Array | null,
  labels: Int32Array | null,
): { readonly kind: "region" } | { readonly kind: "label"; readonly label: number } | null {
  if (face < 0) return null;
  if (mask !== null && (mask[face] ?? 0) !== 0) return { kind: "region" };
  const label = labels?.[face];
  return label !== undefined && label >= 0 ? { kind: "label", label } : null;
}
