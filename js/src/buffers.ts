// Decoding of the binary traits the kernel sends (mesh and shadow arrays).
//
// ipywidgets hands a `traitlets.Bytes` value to the view as a DataView over a buffer
// that may be shared with other traits of the same message, so the typed array must be
// a view at the DataView's own offset. The kernel writes little-endian float32 / uint32,
// which is the byte order of every platform a browser runs WebGL on.

/** A trait value is not the binary array it should be. */
export class DecodeError extends Error {
  override name = "DecodeError";
}

/** An indexed triangle mesh: xyz triples and vertex-index triples. */
export interface TriangleArrays {
  readonly positions: Float32Array;
  readonly indices: Uint32Array;
}

function asBytes(value: unknown, name: string): Uint8Array {
  if (value === null || value === undefined) return new Uint8Array(0);
  if (value instanceof ArrayBuffer) return new Uint8Array(value);
  if (ArrayBuffer.isView(value)) {
    return new Uint8Array(value.buffer, value.byteOffset, value.byteLength);
  }
  throw new DecodeError(`${name}: expected binary data, got ${typeof value}`);
}

function view4<T extends Float32Array | Uint32Array | Int32Array>(
  value: unknown,
  name: string,
  make: (buffer: ArrayBufferLike, byteOffset: number, length: number) => T,
  copy: (bytes: Uint8Array) => T,
): T {
  const bytes = asBytes(value, name);
  if (bytes.byteLength % 4 !== 0) {
    throw new DecodeError(
      `${name}: ${bytes.byteLength} bytes is not a whole number of 4-byte values`,
    );
  }
  // A typed array needs an aligned offset; an unaligned one (possible when buffers are
  // packed) is copied, which is rare and cheap next to the upload to the GPU.
  if (bytes.byteOffset % 4 === 0) return make(bytes.buffer, bytes.byteOffset, bytes.byteLength / 4);
  return copy(bytes.slice());
}

/** A Float32Array view of a float32 binary trait (null / undefined decode as empty). */
export function toFloat32(value: unknown, name = "value"): Float32Array {
  return view4(
    value,
    name,
    (b, o, n) => new Float32Array(b, o, n),
    (c) => new Float32Array(c.buffer, 0, c.byteLength / 4),
  );
}

/** A Uint32Array view of a uint32 binary trait (null / undefined decode as empty). */
export function toUint32(value: unknown, name = "value"): Uint32Array {
  return view4(
    value,
    name,
    (b, o, n) => new Uint32Array(b, o, n),
    (c) => new Uint32Array(c.buffer, 0, c.byteLength / 4),
  );
}

/** An Int32Array view of an int32 binary trait (null / undefined decode as empty). */
export function toInt32(value: unknown, name = "value"): Int32Array {
  return view4(
    value,
    name,
    (b, o, n) => new Int32Array(b, o, n),
    (c) => new Int32Array(c.buffer, 0, c.byteLength / 4),
  );
}

/** A Uint8Array view of a uint8 binary trait (null / undefined decode as empty). */
export function toUint8(value: unknown, name = "value"): Uint8Array {
  return asBytes(value, name);
}

/**
 * Decodes and checks a triangle mesh sent as two binary traits: every coordinate finite,
 * whole triples, and every index naming a vertex. Throws DecodeError otherwise, so a
 * malformed message never reaches the GPU.
 */
export function decodeTriangles(vertices: unknown, faces: unknown, name = "mesh"): TriangleArrays {
  const positions = toFloat32(vertices, `${name} vertices`);
  const indices = toUint32(faces, `${name} faces`);
  if (positions.length % 3 !== 0) {
    throw new DecodeError(
      `${name} vertices: ${positions.length} floats is not a list of xyz triples`,
    );
  }
  if (indices.length % 3 !== 0) {
    throw new DecodeError(`${name} faces: ${indices.length} indices is not a list of triangles`);
  }
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) {
      throw new DecodeError(`${name} vertices: coordinate ${i} is not finite`);
    }
  }
  const vertexCount = positions.length / 3;
  for (let i = 0; i < indices.length; i++) {
    const v = indices[i] ?? 0;
    if (v >= vertexCount) {
      throw new DecodeError(
        `${name} faces: index ${v} at ${i} names no vertex (there are ${vertexCount})`,
      );
    }
  }
  return { positions, indices };
}
