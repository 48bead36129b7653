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
  else if (s.placements === 0) parts.push("click the surface to place an element");
  return parts.join(" · ");
}
