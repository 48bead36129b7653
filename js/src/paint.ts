// The surface's per-face colours: the design's region, the candidate region under the
// cursor, and, while an element is dragged, the faces a drop there would fill.

import { Color } from "three";
import {
  type FacePalette,
  type FaceState,
  facesByLabel,
  labelAt,
  paintFaces,
  type Rgb,
} from "./regions";
import { COLORS, type Scene3D } from "./scene";
import { dropRegion } from "./shadows";

function rgb(hex: number): Rgb {
  const c = new Color(hex); // sRGB -> the linear space vertex colours are blended in
  return [c.r, c.g, c.b];
}

const HOVER: FacePalette = {
  base: rgb(COLORS.surface),
  region: rgb(COLORS.region),
  hover: rgb(COLORS.hover),
  hoverRegion: rgb(COLORS.hoverRegion),
};
const DROP: FacePalette = { ...HOVER, hover: rgb(COLORS.drop), hoverRegion: rgb(COLORS.drop) };
const DROP_REGION: FacePalette = { ...DROP, region: rgb(COLORS.drop) };

export class SurfacePaint {
  private faces: FaceState = { mask: null, labels: null, hover: null };
  private palette: FacePalette = HOVER;
  private labelFaces = new Map<number, Uint32Array>();
  /** Faces in the design's region. */
  regionFaces = 0;

  constructor(private readonly scene: Scene3D) {}

  get mask(): Uint8Array | null {
    return this.faces.mask;
  }

  get hovered(): number | null {
    return this.faces.hover;
  }

  /** New region mask and candidate labels (from the kernel): repaints every face. */
  setData(mask: Uint8Array | null, labels: Int32Array | null): void {
    if (labels !== this.faces.labels) this.labelFaces = labels ? facesByLabel(labels) : new Map();
    this.faces = { mask, labels, hover: labels === null ? null : this.faces.hover };
    let n = 0;
    if (mask) for (const m of mask) if (m !== 0) n++;
    this.regionFaces = n;
    this.repaint();
  }

  /** Highlights the candidate region of `face` (-1: none). */
  hover(face: number): void {
    this.highlight(labelAt(this.faces.labels, face), HOVER);
  }

  /** Tints what a drop at `face` would fill (null: stop); returns how many faces. */
  tint(face: number | null): number {
    const where = face === null ? null : dropRegion(face, this.faces.mask, this.faces.labels);
    if (where === null) {
      this.highlight(null, face === null ? HOVER : DROP);
      return 0;
    }
    if (where.kind === "region") {
      this.highlight(null, DROP_REGION);
      return this.regionFaces;
    }
    this.highlight(where.label, DROP);
    return this.labelFaces.get(where.label)?.length ?? 0;
  }

  private repaint(faces?: ArrayLike<number>): void {
    const colors = this.scene.colors;
    if (!colors) return;
    paintFaces(colors.array as Float32Array, this.faces, this.palette, faces);
    colors.needsUpdate = true;
    this.scene.requestRender();
  }

  /** Highlights candidate `label` with `palette`, repainting only the faces that change. */
  private highlight(label: number | null, palette: FacePalette): void {
    const previous = this.faces.hover;
    if (label === previous && palette === this.palette) return;
    const all = palette.region !== this.palette.region;
    this.faces = { ...this.faces, hover: label };
    this.palette = palette;
    if (all) {
      this.repaint();
      return;
    }
    if (previous !== null) this.repaint(this.labelFaces.get(previous));
    if (label !== null) this.repaint(this.labelFaces.get(label));
  }
}
