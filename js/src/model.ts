// The part of anywidget's model interface the view uses. Trait values are typed
// `unknown` on purpose: the view checks everything it reads before drawing it.

export type Handler = (...args: unknown[]) => void;

export interface AnyModel {
  get(name: string): unknown;
  on(event: string, handler: Handler): void;
  off(event?: string | null, handler?: Handler | null): void;
  send(content: unknown, callbacks?: unknown, buffers?: ArrayBuffer[] | ArrayBufferView[]): void;
}

/** The names of the traits `tabby_widget.TabbyWidget` syncs to the view. */
export const TRAITS = {
  meshVertices: "mesh_vertices",
  meshFaces: "mesh_faces",
  shadowsVertices: "shadows_vertices",
  shadowsFaces: "shadows_faces",
  placements: "placements",
  selected: "selected",
  error: "error",
  logLength: "log_length",
  canUndo: "can_undo",
  canRedo: "can_redo",
  height: "height",
  segmentLabels: "segment_labels",
  regionMask: "region_mask",
  suggestionVertices: "suggestion_vertices",
  suggestionFaces: "suggestion_faces",
  suggestions: "suggestions",
  suggestionIndex: "suggestion_index",
  shapes: "shapes",
  palette: "palette",
  element: "element_name",
  pattern: "pattern",
  texture: "texture",
  busy: "busy",
  solid: "solid",
  solidInfo: "solid_info",
} as const;

/** What the view redraws when a trait changes (anything not listed: the status texts). */
export type Part = "mesh" | "colors" | "shadows" | "suggestion" | "shapes" | "solid" | "status";

export const TRAIT_PARTS: Partial<Record<keyof typeof TRAITS, Part>> = {
  meshVertices: "mesh",
  meshFaces: "mesh",
  shadowsVertices: "shadows",
  shadowsFaces: "shadows",
  placements: "shadows",
  selected: "shadows",
  segmentLabels: "colors",
  regionMask: "colors",
  suggestionVertices: "suggestion",
  suggestionFaces: "suggestion",
  suggestions: "suggestion",
  suggestionIndex: "suggestion",
  shapes: "shapes",
  palette: "shapes",
  element: "shapes",
  solid: "solid",
};
