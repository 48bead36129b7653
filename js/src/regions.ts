// Per-face colouring of the surface: the design's region and the candidate region
// (segment) under the cursor. Kept free of three.js so that it can be tested in plain Node.
//
// The surface is drawn as non-indexed triangles (see `creasedTriangles`), so face `f`
// owns vertices 3f..3f+2 and its colour is 9 floats at 9f of the colour attribute.

import { DecodeError, toInt32, toUint8 } from "./buffers";

/** A linear-space RGB triple, 0..1 per channel. */
export type Rgb = readonly [number, number, number];

export interface FacePalette {
  readonly base: Rgb;
  /** Faces in the design's region. */
  readonly region: Rgb;
  /** Faces of the candidate region under the cursor. */
  readonly hover: Rgb;
  /** Faces that are both. */
  readonly hoverRegion: Rgb;
}

/** What decides a face's colour. */
export interface FaceState {
  /** 1 per face in the region (or null: no region). */
  readonly mask: Uint8Array | null;
  /** Candidate region label per face (or null: no candidates known). */
  readonly labels: Int32Array | null;
  /** Label of the candidate under the cursor, or null. */
  readonly hover: number | null;
}

/**
 * The `segment_labels` trait: one int32 per face, or null when the kernel sends none.
 * A length that does not match the surface is a DecodeError (the labels are of some
 * other mesh, so colouring by them would be wrong).
 */
export function decodeLabels(value: unknown, faceCount: number): Int32Array | null {
  const labels = toInt32(value, "segment labels");
  if (labels.length === 0) return null;
  if (labels.length !== faceCount) {
    throw new DecodeError(
      `segment labels: ${labels.length} labels for a surface of ${faceCount} faces`,
    );
  }
  return labels;
}

/** The `region_mask` trait: one uint8 per face, or null when there is no region. */
export function decodeMask(value: unknown, faceCount: number): Uint8Array | null {
  const mask = toUint8(value, "region mask");
  if (mask.length === 0) return null;
  if (mask.length !== faceCount) {
    throw new DecodeError(`region mask: ${mask.length} values for a surface of ${faceCount} faces`);
  }
  return mask;
}

/** The candidate label of `face`, or null (no labels, a face out of range, a negative label). */
export function labelAt(labels: Int32Array | null, face: number): number | null {
  if (labels === null || !Number.isInteger(face) || face < 0 || face >= labels.length) return null;
  const label = labels[face] ?? -1;
  return label >= 0 ? label : null;
}

/** Faces of each (non-negative) label, in increasing face order. */
export function facesByLabel(labels: Int32Array): Map<number, Uint32Array> {
  const counts = new Map<number, number>();
  for (const label of labels) {
    if (label >= 0) counts.set(label, (counts.get(label) ?? 0) + 1);
  }
  const out = new Map<number, Uint32Array>();
  const fill = new Map<number, number>();
  for (const [label, n] of counts) {
    out.set(label, new Uint32Array(n));
    fill.set(label, 0);
  }
  for (let f = 0; f < labels.length; f++) {
    const label = labels[f] ?? -1;
    if (label < 0) continue;
    const faces = out.get(label);
    const at = fill.get(label) ?? 0;
    if (faces) faces[at] = f;
    fill.set(label, at + 1);
  }
  return out;
}

/** The colour of one face. */
export function faceColor(face: number, state: FaceState, palette: FacePalette): Rgb {
  const inRegion = state.mask !== null && (state.mask[face] ?? 0) !== 0;
  const hovered =
    state.hover !== null && state.labels !== null && state.labels[face] === state.hover;
  if (hovered) return inRegion ? palette.hoverRegion : palette.hover;
  return inRegion ? palette.region : palette.base;
}

/** Writes the colours of `faces` (all of them if omitted) into a 9-floats-per-face array. */
export function paintFaces(
  colors: Float32Array,
  state: FaceState,
  palette: FacePalette,
  faces?: ArrayLike<number>,
): void {
  const total = Math.floor(colors.length / 9);
  const count = faces ? faces.length : total;
  for (let i = 0; i < count; i++) {
    const f = faces ? (faces[i] ?? -1) : i;
    if (f < 0 || f >= total) continue;
    const [r, g, b] = faceColor(f, state, palette);
    const o = 9 * f;
    for (let k = 0; k < 9; k += 3) {
      colors[o + k] = r;
      colors[o + k + 1] = g;
      colors[o + k + 2] = b;
    }
  }
}

/** A fresh colour array (9 floats per face) for `faceCount` faces. */
export function faceColors(
  faceCount: number,
  state: FaceState,
  palette: FacePalette,
): Float32Array {
  const colors = new Float32Array(Math.max(0, faceCount) * 9);
  paintFaces(colors, state, palette);
  return colors;
}
