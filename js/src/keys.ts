// Keyboard shortcuts of the view. They are read on the widget's own root element (which
// has a tabindex), so they act only while the view has focus.

export type KeyAction =
  | "undo"
  | "redo"
  | "remove"
  | "deselect"
  | "accept"
  | "reject"
  | "previous"
  | "next"
  | "copy"
  | "paste";

/** The parts of a KeyboardEvent the mapping looks at. */
export interface KeyLike {
  readonly key: string;
  readonly ctrlKey: boolean;
  readonly metaKey: boolean;
  readonly shiftKey: boolean;
  readonly altKey: boolean;
}

/** What the view shows, as far as the keys care. */
export interface KeyContext {
  /** A placement is selected. */
  readonly selection: boolean;
  /** A suggested pattern is shown. */
  readonly suggestion: boolean;
  /** A placement has been copied (Ctrl/Cmd+C) and can be pasted. */
  readonly clipboard?: boolean;
}

/**
 * The action a key press asks for, or `null` to let the event go on to the page.
 * Ctrl/Cmd+Z undoes, Shift+Ctrl/Cmd+Z and Ctrl/Cmd+Y redo; Delete and Backspace remove
 * the selected placement; Ctrl/Cmd+C copies it and Ctrl/Cmd+V pastes a copy at the
 * cursor. While a suggested pattern is shown, Tab accepts it, Escape
 * rejects it and `[` / `]` show the previous / next one; otherwise Escape clears the
 * selection. Keys act only when there is something for them to act on, so that
 * otherwise they keep their usual meaning in the notebook (Tab still moves the focus).
 */
export function keyAction(event: KeyLike, context: KeyContext): KeyAction | null {
  if (event.altKey) return null;
  const mod = event.ctrlKey || event.metaKey;
  const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
  if (mod && key === "z") return event.shiftKey ? "redo" : "undo";
  if (mod && !event.shiftKey && key === "y") return "redo";
  if (mod && !event.shiftKey && key === "c" && context.selection) return "copy";
  if (mod && !event.shiftKey && key === "v" && context.clipboard) return "paste";
  if (mod || event.shiftKey) return null;
  if (context.suggestion) {
    if (key === "Tab") return "accept";
    if (key === "Escape") return "reject";
    if (key === "[") return "previous";
    if (key === "]") return "next";
  }
  if (!context.selection) return null;
  if (key === "Delete" || key === "Backspace") return "remove";
  if (key === "Escape") return "deselect";
  return null;
}
