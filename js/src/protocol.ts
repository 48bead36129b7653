// The messages between the view and the kernel.
//
// The view owns no design state. A user gesture becomes one *intent* message; the kernel
// validates it, runs one Design operation and publishes the new state as traits, which
// the view draws. Every intent carries an `id` and the kernel answers it with
// `{type: "ack" | "error", id, message}`.

export type Vec3 = readonly [number, number, number];

export type Intent =
  | { readonly type: "pick"; readonly id: string; readonly point: Vec3; readonly face: number }
  | { readonly type: "undo"; readonly id: string }
  | { readonly type: "redo"; readonly id: string }
  | { readonly type: "remove"; readonly id: string; readonly target: number }
  | { readonly type: "select"; readonly id: string; readonly target: number | null }
  | { readonly type: "accept"; readonly id: string; readonly index: number }
  | { readonly type: "reject"; readonly id: string }
  | { readonly type: "cycle"; readonly id: string; readonly step: -1 | 1 }
  | { readonly type: "region"; readonly id: string; readonly point: Vec3; readonly face: number };

export type IntentType = Intent["type"];

/** A fresh request id (a UUID where the browser has one, random hex otherwise). */
export function requestId(): string {
  const c = globalThis.crypto;
  if (c && typeof c.randomUUID === "function") return c.randomUUID();
  const bytes = new Uint8Array(16);
  if (c && typeof c.getRandomValues === "function") c.getRandomValues(bytes);
  else for (let i = 0; i < bytes.length; i++) bytes[i] = Math.floor(Math.random() * 256);
  return Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
}

function isIndex(n: number): boolean {
  return Number.isSafeInteger(n) && n >= 0;
}

function checkedHit(kind: string, point: Vec3, face: number): Vec3 {
  if (point.length !== 3 || !point.every(Number.isFinite)) {
    throw new RangeError(`${kind} point must be three finite numbers, got ${String(point)}`);
  }
  if (!isIndex(face)) throw new RangeError(`${kind} face must be a face index, got ${face}`);
  return [point[0], point[1], point[2]];
}

/** A click on the surface at `point`, on triangle `face` of the kernel's mesh. */
export function pickIntent(point: Vec3, face: number, id = requestId()): Intent {
  return { type: "pick", id, point: checkedHit("pick", point, face), face };
}

/** Make the candidate region (segment) at this surface point the design's region. */
export function regionIntent(point: Vec3, face: number, id = requestId()): Intent {
  return { type: "region", id, point: checkedHit("region", point, face), face };
}

/** Accept suggestion `index` (of the `suggestions` trait): its placements join the design. */
export function acceptIntent(index: number, id = requestId()): Intent {
  if (!isIndex(index))
    throw new RangeError(`accept index must be a suggestion index, got ${index}`);
  return { type: "accept", id, index };
}

/** Reject the suggestions shown. */
export function rejectIntent(id = requestId()): Intent {
  return { type: "reject", id };
}

/** Show the previous (-1) or next (1) suggestion: view state, kept by the kernel. */
export function cycleIntent(step: -1 | 1, id = requestId()): Intent {
  if (step !== -1 && step !== 1) throw new RangeError(`cycle step must be -1 or 1, got ${step}`);
  return { type: "cycle", id, step };
}

export function undoIntent(id = requestId()): Intent {
  return { type: "undo", id };
}

export function redoIntent(id = requestId()): Intent {
  return { type: "redo", id };
}

/** Remove the placement with this id (the one the view shows as selected). */
export function removeIntent(target: number, id = requestId()): Intent {
  if (!isIndex(target)) throw new RangeError(`remove target must be a placement id, got ${target}`);
  return { type: "remove", id, target };
}

/** Select the placement with this id, or clear the selection with `null`. */
export function selectIntent(target: number | null, id = requestId()): Intent {
  if (target !== null && !isIndex(target)) {
    throw new RangeError(`select target must be a placement id or null, got ${target}`);
  }
  return { type: "select", id, target };
}

/** The kernel's answer to one intent. */
export interface Reply {
  readonly type: "ack" | "error";
  readonly id: string;
  readonly message: string;
}

function isRecord(value: unknown): value is Record<string, unknown> {
  return typeof value === "object" && value !== null && !Array.isArray(value);
}

/** Reads a custom message from the kernel; anything that is not a reply gives `null`. */
export function parseReply(msg: unknown): Reply | null {
  if (!isRecord(msg)) return null;
  const { type, id, message } = msg;
  if ((type !== "ack" && type !== "error") || typeof id !== "string") return null;
  return { type, id, message: typeof message === "string" ? message : "" };
}

/** What the view knows of one placement (the `placements` trait). */
export interface PlacementSummary {
  readonly id: number;
  readonly point: Vec3;
  readonly rotation: number;
  readonly scale: number;
  readonly element: string;
  /** `[first, count]`: this placement's faces in the merged shadow mesh. */
  readonly shadow: readonly [number, number];
}

function isVec3(value: unknown): value is Vec3 {
  return (
    Array.isArray(value) &&
    value.length === 3 &&
    value.every((x) => typeof x === "number" && Number.isFinite(x))
  );
}

function isRange(value: unknown): value is readonly [number, number] {
  return (
    Array.isArray(value) && value.length === 2 && value.every((x) => Number.isInteger(x) && x >= 0)
  );
}

/** Reads the `placements` trait, dropping any entry that is not well formed. */
export function parsePlacements(value: unknown): PlacementSummary[] {
  if (!Array.isArray(value)) return [];
  const out: PlacementSummary[] = [];
  for (const item of value) {
    if (!isRecord(item)) continue;
    const { id, point, rotation, scale, element, shadow } = item;
    if (typeof id !== "number" || !isIndex(id) || !isVec3(point)) continue;
    out.push({
      id,
      point,
      rotation: typeof rotation === "number" ? rotation : 0,
      scale: typeof scale === "number" ? scale : 1,
      element: typeof element === "string" ? element : "",
      shadow: isRange(shadow) ? shadow : [0, 0],
    });
  }
  return out;
}

/** What the view knows of one suggested pattern (the `suggestions` trait). */
export interface SuggestionSummary {
  readonly index: number;
  readonly label: string;
  readonly kind: string;
  /** How many placements accepting it adds. */
  readonly count: number;
}

/** Reads the `suggestions` trait, dropping any entry that is not well formed. */
export function parseSuggestions(value: unknown): SuggestionSummary[] {
  if (!Array.isArray(value)) return [];
  const out: SuggestionSummary[] = [];
  for (const item of value) {
    if (!isRecord(item)) continue;
    const { index, label, kind, count } = item;
    if (typeof index !== "number" || !isIndex(index)) continue;
    out.push({
      index,
      label: typeof label === "string" ? label : "",
      kind: typeof kind === "string" ? kind : "",
      count: typeof count === "number" && isIndex(count) ? count : 0,
    });
  }
  return out;
}
