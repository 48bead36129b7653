// Camera framing: how far back a perspective camera must stand to see a whole sphere.

export interface Framing {
  /** Distance from the sphere's centre to the camera. */
  readonly distance: number;
  readonly near: number;
  readonly far: number;
  /** How far the orbit controls may zoom out / in. */
  readonly maxDistance: number;
  readonly minDistance: number;
}

/**
 * Frames a sphere of `radius` in a camera of vertical field of view `fovDeg` and the given
 * aspect (width / height), with `margin` (>= 1) of free space around it. The narrower of
 * the vertical and horizontal fields decides, so tall and wide views both fit.
 */
export function frameSphere(
  radius: number,
  fovDeg: number,
  aspect: number,
  margin = 1.15,
): Framing {
  const r = Number.isFinite(radius) && radius > 0 ? radius : 1;
  const a = Number.isFinite(aspect) && aspect > 0 ? aspect : 1;
  const vfov = (fovDeg * Math.PI) / 180;
  const hfov = 2 * Math.atan(Math.tan(vfov / 2) * a);
  const fov = Math.min(vfov, hfov);
  const distance = (r * margin) / Math.sin(fov / 2);
  const maxDistance = distance * 8;
  return {
    distance,
    near: r / 500,
    far: maxDistance + 2 * r,
    maxDistance,
    minDistance: r / 50,
  };
}

function normalized(x: number, y: number, z: number): readonly [number, number, number] {
  const n = Math.hypot(x, y, z);
  return [x / n, y / n, z / n];
}

/** Direction from the centre to the camera: front-right and above, for a z-up part. */
export const VIEW_DIRECTION = normalized(1, -1.3, 0.8);
