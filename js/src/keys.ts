// Keyboard shortcuts of the view. They are read on the widget's own root element (which
// has a tabindex), so they act only while the view has focus.

export type KeyAction = "undo" | "redo" | "remove" | "deselect";

/** The parts of a KeyboardEvent the mapping looks at. */
export interface KeyLike {
  readonly key: string;
  readonly ctrlKey: boolean;
  readonly metaKey: boolean;
  readonly shiftKey: boolean;
  readonly altKey: boolean;
}

/**
 * The action a key press asks for, or `null` to let the event go on to the page.
 * Ctrl/Cmd+Z undoes, Shift+Ctrl/Cmd+Z and Ctrl/Cmd+Y redo; Delete and Backspace remove
 * the selected placement and Escape clears the selection (only when there is one, so that
 * otherwise the keys keep their usual meaning in the notebook).
 */
export function keyAction(event: KeyLike, hasSelection: boolean): KeyAction | null {
  if (event.altKey) return null;
  const mod = event.ctrlKey || event.metaKey;
  const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
  if (mod && key === "z") return event.shiftKey ? "redo" : "undo";
  if (mod && !event.shiftKey && key === "y") return "redo";
  if (mod || event.shiftKey || !hasSelection) return null;
  if (key === "Delete" || key === "Backspace") return "remove";
  if (key === "Escape") return "deselect";
  return null;
}
