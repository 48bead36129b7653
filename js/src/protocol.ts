// The messages between the view and the kernel.
//
// The view owns no design state. A user gesture becomes one *intent*; the kernel validates
// it, runs one Design operation and publishes the new state as traits, which the view draws.
// Intents travel as anywidget commands (`experimental.invoke("intent", intent)`): the
// kernel's answer `{type: "ack" | "error", id, message}` resolves the call's promise, and a
// download's file bytes come back as the answer's binary buffer.

export type Vec3 = readonly [number, number, number];

/** The pattern settings the panel changes (names as `Design.update_pattern` takes them). */
export interface PatternChanges {
  readonly spacing?: number;
  readonly spacing_v?: number;
  readonly count?: number | null;
  readonly rotation?: number;
  readonly scale?: number;
  readonly fill?: "drop" | "clip";
  readonly element?: string;
}

export type TextureKind = "bump" | "deboss" | "hole" | "hollow";
export type ExportFormat = "stl" | "3mf";
/** What a texture set in the panel applies to: every placement, the selection, the pattern. */
export type TextureTarget = "all" | "selection" | "pattern";

type Hit = { readonly point: Vec3; readonly face: number };

export type Intent =
  | ({ readonly type: "pick"; readonly id: string } & Hit)
  | ({ readonly type: "region"; readonly id: string } & Hit)
  | ({ readonly type: "drop"; readonly id: string; readonly element: string } & Hit)
  | ({ readonly type: "paste"; readonly id: string; readonly source: number } & Hit)
  | {
      readonly type: "move";
      readonly id: string;
      readonly target: number;
      readonly point?: Vec3;
      readonly face?: number;
      readonly rotation?: number;
      readonly scale?: number;
      readonly element?: string;
    }
  | { readonly type: "undo"; readonly id: string }
  | { readonly type: "redo"; readonly id: string }
  | { readonly type: "remove"; readonly id: string; readonly target: number }
  | { readonly type: "select"; readonly id: string; readonly target: number | null }
  | { readonly type: "accept"; readonly id: string; readonly index: number }
  | { readonly type: "reject"; readonly id: string }
  | { readonly type: "cycle"; readonly id: string; readonly step: -1 | 1 }
  | { readonly type: "choose"; readonly id: string; readonly element: string }
  | { readonly type: "pattern"; readonly id: string; readonly changes: PatternChanges }
  | { readonly type: "grow"; readonly id: string; readonly rings: number }
  | {
      readonly type: "texture";
      readonly id: string;
      readonly kind: TextureKind;
      readonly amount: number;
      readonly target: TextureTarget;
    }
  | { readonly type: "build"; readonly id: string }
  | { readonly type: "cancel"; readonly id: string }
  | {
      readonly type: "stroke";
      readonly id: string;
      readonly points: readonly Vec3[];
      readonly faces: readonly number[];
    }
  | { readonly type: "download"; readonly id: string; readonly format: ExportFormat };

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

function checkedHit(kind: string, point: Vec3, face: number): Hit {
  if (point.length !== 3 || !point.every(Number.isFinite)) {
    throw new RangeError(`${kind} point must be three finite numbers, got ${String(point)}`);
  }
  if (!isIndex(face)) throw new RangeError(`${kind} face must be a face index, got ${face}`);
  return { point: [point[0], point[1], point[2]], face };
}

function checkedId(kind: string, target: number): number {
  if (!isIndex(target))
    throw new RangeError(`${kind} target must be a placement id, got ${target}`);
  return target;
}

/** A click on the surface at `point`, on triangle `face` of the kernel's mesh. */
export function pickIntent(point: Vec3, face: number, id = requestId()): Intent {
  return { type: "pick", id, ...checkedHit("pick", point, face) };
}

/** Make the candidate region (segment) at this surface point the design's region. */
export function regionIntent(point: Vec3, face: number, id = requestId()): Intent {
  return { type: "region", id, ...checkedHit("region", point, face) };
}

/** A palette element dropped on the surface: one `place`. */
export function dropIntent(element: string, point: Vec3, face: number, id = requestId()): Intent {
  return { type: "drop", id, element, ...checkedHit("drop", point, face) };
}

/** Ctrl/Cmd+V: a copy of placement `source` (the one copied) at this surface point. */
export function pasteIntent(source: number, point: Vec3, face: number, id = requestId()): Intent {
  return {
    type: "paste",
    id,
    source: checkedId("paste", source),
    ...checkedHit("paste", point, face),
  };
}

/** Move, turn, scale or re-shape one placement: one `move` (only the fields given change). */
export function moveIntent(
  target: number,
  change: {
    readonly at?: { readonly point: Vec3; readonly face: number };
    readonly rotation?: number;
    readonly scale?: number;
    readonly element?: string;
  },
  id = requestId(),
): Intent {
  const out: {
    type: "move";
    id: string;
    target: number;
    point?: Vec3;
    face?: number;
    rotation?: number;
    scale?: number;
    element?: string;
  } = { type: "move", id, target: checkedId("move", target) };
  if (change.at) Object.assign(out, checkedHit("move", change.at.point, change.at.face));
  if (change.rotation !== undefined) {
    if (!Number.isFinite(change.rotation)) throw new RangeError("move rotation must be finite");
    out.rotation = change.rotation;
  }
  if (change.scale !== undefined) {
    if (!(Number.isFinite(change.scale) && change.scale > 0)) {
      throw new RangeError("move scale must be a positive number");
    }
    out.scale = change.scale;
  }
  if (change.element !== undefined) out.element = change.element;
  return out;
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
  return { type: "remove", id, target: checkedId("remove", target) };
}

/** Select the placement with this id, or clear the selection with `null`. */
export function selectIntent(target: number | null, id = requestId()): Intent {
  if (target !== null && !isIndex(target)) {
    throw new RangeError(`select target must be a placement id or null, got ${target}`);
  }
  return { type: "select", id, target };
}

/** Make palette element `element` what a click places. */
export function chooseIntent(element: string, id = requestId()): Intent {
  return { type: "choose", id, element };
}

/** Change the accepted pattern: one `update_pattern`. */
export function patternIntent(changes: PatternChanges, id = requestId()): Intent {
  return { type: "pattern", id, changes };
}

/** Grow (rings > 0) or shrink (rings < 0) the design's region by whole rings of faces. */
export function growIntent(rings: number, id = requestId()): Intent {
  if (!Number.isSafeInteger(rings) || rings === 0) {
    throw new RangeError(`grow rings must be a non-zero whole number, got ${rings}`);
  }
  return { type: "grow", id, rings };
}

/**
 * Set the texture: its kind and its one amount (height, depth or wall thickness, mm), for
 * every placement or for one layer (the selection, the accepted pattern).
 */
export function textureIntent(
  kind: TextureKind,
  amount: number,
  target: TextureTarget = "all",
  id = requestId(),
): Intent {
  if (!(Number.isFinite(amount) && amount > 0)) {
    throw new RangeError(`texture amount must be a positive number, got ${amount}`);
  }
  return { type: "texture", id, kind, amount, target };
}

/** Most points a stroke sends (the kernel's limit; longer strokes are thinned evenly). */
export const MAX_STROKE_POINTS = 500;

/**
 * A line drawn across the surface (ray hits in drawing order): the kernel offers a curve
 * pattern of the selected placement along it.
 */
export function strokeIntent(
  hits: readonly { point: Vec3; face: number }[],
  id = requestId(),
): Intent {
  if (hits.length < 2) throw new RangeError("a stroke needs at least two points");
  const n = Math.min(hits.length, MAX_STROKE_POINTS);
  const kept: Hit[] = [];
  for (let i = 0; i < n; i++) {
    const h = hits[Math.round((i * (hits.length - 1)) / (n - 1))];
    if (h) kept.push(checkedHit("stroke", h.point, h.face));
  }
  return { type: "stroke", id, points: kept.map((h) => h.point), faces: kept.map((h) => h.face) };
}

export function buildIntent(id = requestId()): Intent {
  return { type: "build", id };
}

/** Stops the running build at its next progress report; the design stays as it is. */
export function cancelIntent(id = requestId()): Intent {
  return { type: "cancel", id };
}

export function downloadIntent(format: ExportFormat, id = requestId()): Intent {
  return { type: "download", id, format };
}

/** The kernel's answer to one intent. */
export interface Reply {
  readonly type: "ack" | "error";
  readonly id: string;
  readonly message: string;
  /** A download's file name and MIME type. */
  readonly filename?: string;
  readonly mime?: string;
}

function isRecord(value: unknown): value is Record<string, unknown> {
  return typeof value === "object" && value !== null && !Array.isArray(value);
}

/** Reads the kernel's answer; anything that is not a reply gives `null`. */
export function parseReply(msg: unknown): Reply | null {
  if (!isRecord(msg)) return null;
  const { type, id, message, filename, mime } = msg;
  if ((type !== "ack" && type !== "error") || typeof id !== "string") return null;
  const reply: { -readonly [K in keyof Reply]: Reply[K] } = {
    type,
    id,
    message: typeof message === "string" ? message : "",
  };
  if (typeof filename === "string") reply.filename = filename;
  if (typeof mime === "string") reply.mime = mime;
  return reply;
}

/** What the view knows of one placement (the `placements` trait). */
export interface PlacementSummary {
  readonly id: number;
  readonly point: Vec3;
  readonly normal: Vec3;
  readonly rotation: number;
  readonly scale: number;
  readonly element: string;
  /** Index into the `shapes` trait: this placement's element outline and triangulation. */
  readonly shape: number;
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

function finite(value: unknown, fallback: number): number {
  return typeof value === "number" && Number.isFinite(value) ? value : fallback;
}

/** Reads the `placements` trait, dropping any entry that is not well formed. */
export function parsePlacements(value: unknown): PlacementSummary[] {
  if (!Array.isArray(value)) return [];
  const out: PlacementSummary[] = [];
  for (const item of value) {
    if (!isRecord(item)) continue;
    const { id, point, normal, rotation, scale, element, shape, shadow } = item;
    if (typeof id !== "number" || !isIndex(id) || !isVec3(point)) continue;
    out.push({
      id,
      point,
      normal: isVec3(normal) ? normal : [0, 0, 1],
      rotation: finite(rotation, 0),
      scale: finite(scale, 1),
      element: typeof element === "string" ? element : "",
      shape: typeof shape === "number" && isIndex(shape) ? shape : -1,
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

/** The accepted pattern the panel adjusts (the `pattern` trait), or null. */
export interface PatternSummary {
  readonly label: string;
  readonly kind: string;
  readonly spacing: number;
  /** The second spacing of a grid, or null. */
  readonly spacingV: number | null;
  readonly count: number | null;
  readonly rotation: number;
  readonly scale: number;
  readonly fill: "drop" | "clip";
  readonly element: string;
  readonly placements: number;
}

export function parsePattern(value: unknown): PatternSummary | null {
  if (!isRecord(value) || typeof value.kind !== "string") return null;
  const v = value;
  const kind = value.kind;
  const spacing = finite(v.spacing, Number.NaN);
  if (!Number.isFinite(spacing)) return null;
  return {
    label: typeof v.label === "string" ? v.label : kind,
    kind,
    spacing,
    spacingV: typeof v.spacing_v === "number" && Number.isFinite(v.spacing_v) ? v.spacing_v : null,
    count: typeof v.count === "number" && isIndex(v.count) ? v.count : null,
    rotation: finite(v.rotation, 0),
    scale: finite(v.scale, 1),
    fill: v.fill === "clip" ? "clip" : "drop",
    element: typeof v.element === "string" ? v.element : "",
    placements: typeof v.placements === "number" && isIndex(v.placements) ? v.placements : 0,
  };
}

/** One texture: its kind and its one amount (mm). */
export interface TextureSettings {
  readonly kind: TextureKind;
  readonly amount: number;
}

/**
 * The `texture` trait: the texture that applies to what is selected (`kind`, `amount`),
 * what an edit of it applies to (`target`: the selection's own layer, the accepted
 * pattern's, or all), and each target's texture (null where there is no such target).
 */
export interface TextureSummary extends TextureSettings {
  readonly target: TextureTarget;
  readonly targets: {
    readonly all: TextureSettings;
    readonly selection: TextureSettings | null;
    readonly pattern: TextureSettings | null;
  };
}

const TEXTURE_KINDS: readonly TextureKind[] = ["bump", "deboss", "hole", "hollow"];
const TEXTURE_TARGETS: readonly TextureTarget[] = ["all", "selection", "pattern"];

function parseSettings(value: unknown): TextureSettings | null {
  if (!isRecord(value)) return null;
  const kind = TEXTURE_KINDS.find((k) => k === value.kind);
  const amount = value.amount;
  const positive = typeof amount === "number" && Number.isFinite(amount) && amount > 0;
  return kind !== undefined && positive ? { kind, amount } : null;
}

export function parseTexture(value: unknown): TextureSummary {
  const record = isRecord(value) ? value : {};
  const shown: TextureSettings = {
    kind: TEXTURE_KINDS.find((k) => k === record.kind) ?? "bump",
    amount: finite(record.amount, 0.6),
  };
  const given = isRecord(record.targets) ? record.targets : {};
  const targets = {
    all: parseSettings(given.all) ?? shown,
    selection: parseSettings(given.selection),
    pattern: parseSettings(given.pattern),
  };
  const named = TEXTURE_TARGETS.find((t) => t === record.target) ?? "all";
  const target = targets[named] === null ? "all" : named;
  return { ...shown, target, targets };
}
