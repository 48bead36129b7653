import { describe, expect, it } from "vitest";
import { type KeyContext, type KeyLike, keyAction } from "./keys";

function key(k: string, mods: Partial<Omit<KeyLike, "key">> = {}): KeyLike {
  return { key: k, ctrlKey: false, metaKey: false, shiftKey: false, altKey: false, ...mods };
}

const NOTHING: KeyContext = { selection: false, suggestion: false };
const SELECTED: KeyContext = { selection: true, suggestion: false };
const SUGGESTED: KeyContext = { selection: false, suggestion: true };
const BOTH: KeyContext = { selection: true, suggestion: true };

describe("keyAction", () => {
  it("undoes with Ctrl+Z and Cmd+Z", () => {
    expect(keyAction(key("z", { ctrlKey: true }), NOTHING)).toBe("undo");
    expect(keyAction(key("z", { metaKey: true }), BOTH)).toBe("undo");
  });

  it("redoes with Shift+Ctrl+Z (either case) and Ctrl+Y", () => {
    expect(keyAction(key("Z", { ctrlKey: true, shiftKey: true }), NOTHING)).toBe("redo");
    expect(keyAction(key("z", { metaKey: true, shiftKey: true }), NOTHING)).toBe("redo");
    expect(keyAction(key("y", { ctrlKey: true }), NOTHING)).toBe("redo");
  });

  it("removes and deselects only when something is selected", () => {
    expect(keyAction(key("Delete"), SELECTED)).toBe("remove");
    expect(keyAction(key("Backspace"), SELECTED)).toBe("remove");
    expect(keyAction(key("Escape"), SELECTED)).toBe("deselect");
    expect(keyAction(key("Delete"), NOTHING)).toBeNull();
    expect(keyAction(key("Escape"), NOTHING)).toBeNull();
  });

  it("accepts, rejects and cycles suggestions while one is shown", () => {
    for (const context of [SUGGESTED, BOTH]) {
      expect(keyAction(key("Tab"), context)).toBe("accept");
      expect(keyAction(key("Escape"), context)).toBe("reject");
      expect(keyAction(key("["), context)).toBe("previous");
      expect(keyAction(key("]"), context)).toBe("next");
    }
    expect(keyAction(key("Delete"), BOTH)).toBe("remove");
  });

  it("leaves Tab, brackets and Shift+Tab to the page when no suggestion is shown", () => {
    for (const k of ["Tab", "[", "]"]) {
      expect(keyAction(key(k), NOTHING)).toBeNull();
      expect(keyAction(key(k), SELECTED)).toBeNull();
    }
    expect(keyAction(key("Tab", { shiftKey: true }), SUGGESTED)).toBeNull();
    expect(keyAction(key("Tab", { ctrlKey: true }), SUGGESTED)).toBeNull();
  });

  it("leaves every other key to the page", () => {
    expect(keyAction(key("z"), BOTH)).toBeNull();
    expect(keyAction(key("z", { ctrlKey: true, altKey: true }), BOTH)).toBeNull();
    expect(keyAction(key("Delete", { ctrlKey: true }), BOTH)).toBeNull();
    expect(keyAction(key("Enter", { shiftKey: true }), BOTH)).toBeNull();
    expect(keyAction(key("a", { ctrlKey: true }), BOTH)).toBeNull();
    expect(keyAction(key("Enter"), SUGGESTED)).toBeNull();
  });
});

describe("copy and paste keys", () => {
  it("copies only with a selection and pastes only with something copied", () => {
    expect(keyAction(key("c", { ctrlKey: true }), SELECTED)).toBe("copy");
    expect(keyAction(key("c", { metaKey: true }), SELECTED)).toBe("copy");
    expect(keyAction(key("c", { ctrlKey: true }), NOTHING)).toBeNull();
    expect(keyAction(key("v", { ctrlKey: true }), NOTHING)).toBeNull();
    expect(keyAction(key("v", { ctrlKey: true }), { ...NOTHING, clipboard: true })).toBe("paste");
    expect(keyAction(key("V", { metaKey: true }), { ...BOTH, clipboard: true })).toBe("paste");
    // Shift+Ctrl+V is the browser's "paste as plain text": left alone.
    expect(
      keyAction(key("V", { ctrlKey: true, shiftKey: true }), { ...BOTH, clipboard: true }),
    ).toBeNull();
  });
});
