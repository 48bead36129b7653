// The palette: the elements a designer can drag onto the part (the presets and anything
// added with `w.add_element(el, name=...)`), and the element shapes the browser bends
// into drag shadows (the `shapes` trait: each element's triangulation and outline).

import { DecodeError, toFloat32, toUint32 } from "./buffers";
import { element, outlinePath } from "./dom";
import type { Shape } from "./shadows";

export interface ShapeData extends Shape {
  /** Outline rings, 2 floats per vertex each (exterior first, then holes). */
  readonly rings: readonly Float32Array[];
}

export interface PaletteEntry {
  readonly name: string;
  /** Index into the shapes. */
  readonly shape: number;
}

function isRecord(value: unknown): value is Record<string, unknown> {
  return typeof value === "object" && value !== null && !Array.isArray(value);
}

/** One entry of the `shapes` trait; throws DecodeError if its arrays are malformed. */
export function parseShape(value: unknown): ShapeData {
  if (!isRecord(value)) throw new DecodeError("shape: not an object");
  const name = typeof value.name === "string" ? value.name : "";
  const size = typeof value.size === "number" && value.size > 0 ? value.size : 1;
  const uv = toFloat32(value.uv, `shape ${name} uv`);
  const faces = toUint32(value.faces, `shape ${name} faces`);
  const outline = toFloat32(value.outline, `shape ${name} outline`);
  if (uv.length % 2 !== 0 || faces.length % 3 !== 0 || outline.length % 2 !== 0) {
    throw new DecodeError(`shape ${name}: arrays are not whole (u, v) pairs and triangles`);
  }
  const n = uv.length / 2;
  for (const f of faces) {
    if (f >= n) throw new DecodeError(`shape ${name}: triangle names vertex ${f} of ${n}`);
  }
  for (const x of uv) if (!Number.isFinite(x)) throw new DecodeError(`shape ${name}: not finite`);
  const lengths = Array.isArray(value.rings) ? value.rings : [outline.length / 2];
  const rings: Float32Array[] = [];
  let at = 0;
  for (const k of lengths) {
    if (typeof k !== "number" || !Number.isInteger(k) || k < 0 || at + 2 * k > outline.length) {
      throw new DecodeError(`shape ${name}: ring lengths do not fit the outline`);
    }
    rings.push(outline.subarray(at, at + 2 * k));
    at += 2 * k;
  }
  return { name, size, uv, faces, rings };
}

/** The `shapes` trait; an entry that does not decode is kept as an empty shape. */
export function parseShapes(value: unknown): ShapeData[] {
  if (!Array.isArray(value)) return [];
  return value.map((v) => {
    try {
      return parseShape(v);
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      return { name: "", size: 1, uv: new Float32Array(0), faces: new Uint32Array(0), rings: [] };
    }
  });
}

/** The `palette` trait: entries whose shape index is in range. */
export function parsePalette(value: unknown, shapeCount: number): PaletteEntry[] {
  if (!Array.isArray(value)) return [];
  const out: PaletteEntry[] = [];
  for (const item of value) {
    if (!isRecord(item) || typeof item.name !== "string") continue;
    const shape = item.shape;
    if (typeof shape !== "number" || !Number.isInteger(shape) || shape < 0) continue;
    if (shape >= shapeCount) continue;
    out.push({ name: item.name, shape });
  }
  return out;
}

/** The palette strip: one tile per element; a press on a tile starts a drag. */
export class PaletteView {
  readonly root: HTMLDivElement;
  private entries: PaletteEntry[] = [];

  constructor(
    private readonly onPress: (name: string, e: PointerEvent) => void,
    private readonly onChoose: (name: string) => void,
    signal: AbortSignal,
  ) {
    this.root = element("div", {
      class: "tabby-palette",
      role: "toolbar",
      "aria-label": "elements: drag one onto the part",
      "data-testid": "tabby-palette",
    });
    this.root.addEventListener(
      "pointerdown",
      (e) => {
        const tile = (e.target as HTMLElement).closest<HTMLElement>(".tabby-tile");
        const name = tile?.dataset.element;
        if (name === undefined || e.button !== 0) return;
        e.preventDefault();
        this.onPress(name, e);
      },
      { signal },
    );
    this.root.addEventListener(
      "keydown",
      (e) => {
        const tile = (e.target as HTMLElement).closest<HTMLElement>(".tabby-tile");
        const name = tile?.dataset.element;
        if (name !== undefined && (e.key === "Enter" || e.key === " ")) {
          e.preventDefault();
          this.onChoose(name);
        }
      },
      { signal },
    );
  }

  get names(): string[] {
    return this.entries.map((e) => e.name);
  }

  update(entries: PaletteEntry[], shapes: readonly ShapeData[], current: string): void {
    this.entries = entries;
    const tiles = entries.map((entry) => {
      const shape = shapes[entry.shape];
      const tile = element("button", {
        type: "button",
        class: "tabby-tile",
        "data-element": entry.name,
        "data-testid": `tabby-element-${entry.name}`,
        "aria-pressed": entry.name === current ? "true" : "false",
        title: `${entry.name}${shape ? ` (${shape.size.toFixed(1)} mm)` : ""}: drag onto the part, or click to place it with the next click`,
      });
      const d = shape ? outlinePath(shape.rings, shape.size) : "";
      tile.innerHTML = `<svg viewBox="0 0 30 30" aria-hidden="true"><path d="${d}" fill="#5a6170" fill-rule="evenodd"/></svg>`;
      return tile;
    });
    this.root.replaceChildren(...tiles);
    this.root.hidden = entries.length === 0;
  }
}
