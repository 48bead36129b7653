// Reading the property panel's fields: text typed by a person into numbers the kernel
// accepts, or a message saying what is wrong (shown beside the field, nothing is sent).

export interface NumberRule {
  readonly label: string;
  readonly min: number;
  readonly max: number;
  /** A whole number (a count). */
  readonly integer?: boolean;
  /** An empty field means "no limit" (null). */
  readonly emptyIsNull?: boolean;
  /** The value must be greater than `min`, not equal to it. */
  readonly exclusiveMin?: boolean;
}

export type Parsed<T> =
  | { readonly ok: true; readonly value: T }
  | { readonly ok: false; readonly message: string };

/** Parses a field's text by `rule`; accepts a decimal comma ("2,5") and surrounding blanks. */
export function parseField(text: string, rule: NumberRule): Parsed<number | null> {
  const t = text.trim().replace(",", ".");
  if (t === "") {
    return rule.emptyIsNull
      ? { ok: true, value: null }
      : { ok: false, message: `${rule.label} needs a number` };
  }
  // Number("") and Number(" ") are 0 and Number("0x10") is 16: accept plain decimals only.
  if (!/^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i.test(t)) {
    return { ok: false, message: `${rule.label}: ${JSON.stringify(text)} is not a number` };
  }
  const value = Number(t);
  if (!Number.isFinite(value)) {
    return { ok: false, message: `${rule.label}: ${text} is too large` };
  }
  if (rule.integer && !Number.isInteger(value)) {
    return { ok: false, message: `${rule.label} must be a whole number, got ${t}` };
  }
  const low = rule.exclusiveMin ? value <= rule.min : value < rule.min;
  if (low || value > rule.max) {
    const lo = rule.exclusiveMin ? `more than ${rule.min}` : `at least ${rule.min}`;
    return { ok: false, message: `${rule.label} must be ${lo} and at most ${rule.max}` };
  }
  return { ok: true, value };
}

/** The rules of the panel's fields (mm and degrees; the kernel checks them again). */
export const RULES = {
  rotation: { label: "rotation", min: -3600, max: 3600 },
  scale: { label: "scale", min: 0, max: 100, exclusiveMin: true },
  spacing: { label: "spacing", min: 0, max: 10_000, exclusiveMin: true },
  count: { label: "count", min: 1, max: 100_000, integer: true, emptyIsNull: true },
  amount: { label: "amount", min: 0, max: 1_000, exclusiveMin: true },
} as const satisfies Record<string, NumberRule>;

/** What the texture kind's one amount is called in the panel (and in `design.texture`). */
export function amountName(kind: string): "height" | "depth" | "thickness" {
  if (kind === "bump") return "height";
  if (kind === "hollow") return "thickness";
  return "depth";
}

/** A number as a field shows it: at most 3 decimals, no trailing zeros. */
export function formatNumber(value: number | null): string {
  if (value === null || !Number.isFinite(value)) return "";
  return String(Math.round(value * 1000) / 1000);
}
