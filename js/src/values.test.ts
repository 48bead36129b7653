import { describe, expect, it } from "vitest";
import { amountName, formatNumber, parseField, RULES } from "./values";

describe("parseField", () => {
  it("reads decimals, a decimal comma and blanks", () => {
    expect(parseField(" 2.5 ", RULES.spacing)).toEqual({ ok: true, value: 2.5 });
    expect(parseField("2,5", RULES.spacing)).toEqual({ ok: true, value: 2.5 });
    expect(parseField(".5", RULES.scale)).toEqual({ ok: true, value: 0.5 });
    expect(parseField("-45", RULES.rotation)).toEqual({ ok: true, value: -45 });
    expect(parseField("1e1", RULES.spacing)).toEqual({ ok: true, value: 10 });
  });

  it("refuses what is not a plain number, saying why", () => {
    for (const text of ["", "abc", "0x10", "1..2", "NaN", "Infinity", "2 mm"]) {
      const r = parseField(text, RULES.spacing);
      expect(r.ok).toBe(false);
      if (!r.ok) expect(r.message).toMatch(/^spacing/);
    }
    expect(parseField("1e400", RULES.spacing)).toEqual({
      ok: false,
      message: "spacing: 1e400 is too large",
    });
  });

  it("keeps values in range and counts whole", () => {
    expect(parseField("0", RULES.spacing).ok).toBe(false); // exclusive minimum
    expect(parseField("0", RULES.rotation)).toEqual({ ok: true, value: 0 });
    expect(parseField("4000", RULES.rotation).ok).toBe(false);
    expect(parseField("2.5", RULES.count)).toEqual({
      ok: false,
      message: "count must be a whole number, got 2.5",
    });
    expect(parseField("0", RULES.count).ok).toBe(false);
    expect(parseField("12", RULES.count)).toEqual({ ok: true, value: 12 });
    expect(parseField("", RULES.count)).toEqual({ ok: true, value: null }); // fill the region
  });
});

describe("amountName and formatNumber", () => {
  it("names each texture's amount as design.texture takes it", () => {
    expect(amountName("bump")).toBe("height");
    expect(amountName("deboss")).toBe("depth");
    expect(amountName("hole")).toBe("depth");
    expect(amountName("hollow")).toBe("thickness");
  });

  it("shows at most three decimals", () => {
    expect(formatNumber(5.941740689895463)).toBe("5.942");
    expect(formatNumber(2)).toBe("2");
    expect(formatNumber(null)).toBe("");
    expect(formatNumber(Number.NaN)).toBe("");
  });
});
