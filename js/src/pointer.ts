// Pointer gestures: telling a click from an orbit drag, and canvas coordinates for rays.

export interface PointerDown {
  readonly x: number;
  readonly y: number;
  readonly button: number;
  readonly pointerId: number;
}

export interface PointerUp {
  readonly x: number;
  readonly y: number;
  readonly button: number;
  readonly pointerId: number;
}

/**
 * Whether a press and release are a click (primary button, same pointer, moved less than
 * `tolerance` CSS pixels) rather than the end of a drag that orbited the camera.
 */
export function isClick(down: PointerDown | null, up: PointerUp, tolerance = 4): boolean {
  if (down === null) return false;
  if (down.button !== 0 || up.button !== 0 || down.pointerId !== up.pointerId) return false;
  return Math.hypot(up.x - down.x, up.y - down.y) < tolerance;
}

export interface RectLike {
  readonly left: number;
  readonly top: number;
  readonly width: number;
  readonly height: number;
}

/** Normalised device coordinates (-1..1, y up) of a client-space point over `rect`. */
export function toNdc(clientX: number, clientY: number, rect: RectLike): [number, number] {
  const w = rect.width > 0 ? rect.width : 1;
  const h = rect.height > 0 ? rect.height : 1;
  return [((clientX - rect.left) / w) * 2 - 1, -((clientY - rect.top) / h) * 2 + 1];
}
