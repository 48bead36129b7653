// The text of the view's status line.

export interface StatusInput {
  readonly placements: number;
  /** Id of the selected placement, or a negative number when none is. */
  readonly selected: number;
  /** Number of records in the design's log. */
  readonly operations: number;
  /** Intents sent and not answered yet. */
  readonly pending: number;
}

function plural(n: number, word: string): string {
  return `${n} ${word}${n === 1 ? "" : "s"}`;
}

export function statusText(s: StatusInput): string {
  const parts = [plural(s.placements, "placement")];
  parts.push(s.selected >= 0 ? `#${s.selected} selected` : "none selected");
  parts.push(plural(s.operations, "operation"));
  if (s.pending > 0) parts.push("working…");
  else if (s.placements === 0) {
    parts.push("drag an element from the palette onto the part, or click the surface to place one");
  }
  return parts.join(" · ");
}

/** What the suggestion line needs of one suggested pattern. */
export interface SuggestionLine {
  readonly label: string;
  readonly kind: string;
  readonly count: number;
}

/**
 * The suggestion line: the pattern shown, which of how many, and the keys, e.g.
 * `grid 7 x 5, 4.0 mm  (1/3)  Tab accept · Esc reject · [ ] cycle`.
 */
export function suggestionText(suggestions: readonly SuggestionLine[], index: number): string {
  const shown = Number.isInteger(index) && index >= 0 ? suggestions[index] : undefined;
  if (shown === undefined) {
    return suggestions.length > 0
      ? plural(suggestions.length, "suggested pattern")
      : "no suggested pattern: place two or three elements to demonstrate one";
  }
  const name = shown.label || `${shown.kind || "pattern"} of ${plural(shown.count, "element")}`;
  const keys = ["Tab accept", "Esc reject"];
  if (suggestions.length > 1) keys.push("[ ] cycle");
  return `${name}  (${index + 1}/${suggestions.length})  ${keys.join(" · ")}`;
}

/** The other suggestions than the one shown, e.g. `also: row of 12, 3.0 mm · row of 5 around`. */
export function alternativesText(suggestions: readonly SuggestionLine[], index: number): string {
  const others = suggestions
    .filter((_, i) => i !== index)
    .map((s) => s.label || `${s.kind || "pattern"} of ${plural(s.count, "element")}`);
  return others.length > 0 ? `also: ${others.join(" · ")}` : "";
}

/** The accepted pattern, named, e.g. `grid 19 x 11, 5.0 mm (209 placed) — adjust in the panel`. */
export function patternText(pattern: { label: string; placements: number } | null): string {
  if (pattern === null) return "";
  return `accepted ${pattern.label} (${plural(pattern.placements, "placement")}) — adjust in the panel`;
}
