import { describe, expect, it } from "vitest";
import { DecodeError, decodeTriangles, toFloat32, toUint32 } from "./buffers";

function bytesOf(array: Float32Array | Uint32Array): DataView {
  return new DataView(array.buffer, array.byteOffset, array.byteLength);
}

describe("toFloat32 / toUint32", () => {
  it("views a DataView at its own offset without copying", () => {
    const backing = new ArrayBuffer(32);
    new Float32Array(backing, 8, 3).set([1.5, -2, 3]);
    const dv = new DataView(backing, 8, 12);
    const out = toFloat32(dv);
    expect(Array.from(out)).toEqual([1.5, -2, 3]);
    expect(out.buffer).toBe(backing);
  });

  it("copies an unaligned DataView", () => {
    const backing = new ArrayBuffer(16);
    const dv = new DataView(backing, 1, 8);
    dv.setUint32(0, 7, true);
    dv.setUint32(4, 9, true);
    expect(Array.from(toUint32(dv))).toEqual([7, 9]);
  });

  it("accepts ArrayBuffer, typed arrays and empty values", () => {
    expect(Array.from(toUint32(new Uint32Array([4, 5]).buffer))).toEqual([4, 5]);
    expect(Array.from(toFloat32(new Float32Array([0.25])))).toEqual([0.25]);
    expect(toFloat32(null).length).toBe(0);
    expect(toUint32(undefined).length).toBe(0);
  });

  it("rejects lengths that are not whole 4-byte values and non-binary values", () => {
    expect(() => toFloat32(new DataView(new ArrayBuffer(6)), "v")).toThrow(DecodeError);
    expect(() => toFloat32(new DataView(new ArrayBuffer(6)), "v")).toThrow(/6 bytes/);
    expect(() => toUint32("abc")).toThrow(/expected binary data/);
    expect(() => toUint32([1, 2, 3])).toThrow(DecodeError);
  });
});

describe("decodeTriangles", () => {
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]);

  it("decodes a well-formed triangle", () => {
    const mesh = decodeTriangles(bytesOf(positions), bytesOf(new Uint32Array([0, 1, 2])));
    expect(mesh.positions.length).toBe(9);
    expect(Array.from(mesh.indices)).toEqual([0, 1, 2]);
  });

  it("rejects partial triples", () => {
    expect(() => decodeTriangles(bytesOf(new Float32Array(4)), null)).toThrow(/xyz triples/);
    expect(() => decodeTriangles(bytesOf(positions), bytesOf(new Uint32Array([0, 1])))).toThrow(
      /triangles/,
    );
  });

  it("rejects indices past the last vertex", () => {
    expect(() => decodeTriangles(bytesOf(positions), bytesOf(new Uint32Array([0, 1, 3])))).toThrow(
      /index 3 at 2 names no vertex \(there are 3\)/,
    );
  });

  it("rejects non-finite coordinates", () => {
    const bad = new Float32Array([0, 0, 0, Number.NaN, 0, 0, 0, 1, 0]);
    expect(() => decodeTriangles(bytesOf(bad), bytesOf(new Uint32Array([0, 1, 2])))).toThrow(
      /coordinate 3 is not finite/,
    );
  });

  it("decodes an empty mesh as empty", () => {
    const mesh = decodeTriangles(null, null);
    expect(mesh.positions.length).toBe(0);
    expect(mesh.indices.length).toBe(0);
  });
});
