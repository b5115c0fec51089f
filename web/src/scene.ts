// The scene format of stipple/viewer/scene.py: "STPL", a uint32 header length, a JSON header,
// then 8-byte aligned arrays. Meshes and volumes from `stipple view` and the built-in bunny
// arrive in it, exactly as the Python loaders made them.

export interface MeshData {
  kind: "mesh";
  name: string;
  positions: Float32Array; // in the unit cube, aspect kept
  normals: Float32Array;   // unit length
  indices: Uint32Array;
  centre: number[];
  radius: number;
  encloses: boolean;       // bounds solids seen from outside: back faces culled (mesh_arrays.encloses)
}

export interface VolumeData {
  kind: "volume";
  name: string;
  dims: [number, number, number];   // x, y, z
  texels: Uint16Array;               // [z, y, x], 0 is valueRange[0], 65535 valueRange[1]
  valueRange: [number, number];
  spacing: [number, number, number];
  texToObject: number[];              // row-major 4x4: texture coordinates -> unit cube
}

export type SceneData = MeshData | VolumeData;

type ArrayEntry = { dtype: string; shape: number[]; offset: number; bytes: number };
const CONSTRUCTORS = {
  float32: Float32Array, uint32: Uint32Array, uint16: Uint16Array, uint8: Uint8Array,
} as const;

export function decodeBuffer(buffer: ArrayBuffer): { header: Record<string, any>;
    arrays: Record<string, { data: ArrayLike<number> & ArrayBufferView; shape: number[] }> } {
  const bytes = new Uint8Array(buffer);
  if (bytes.length < 8 || String.fromCharCode(...bytes.slice(0, 4)) !== "STPL") {
    throw new Error("not a stipple scene buffer");
  }
  const length = new DataView(buffer).getUint32(4, true);
  const header = JSON.parse(new TextDecoder().decode(bytes.slice(8, 8 + length)));
  const start = 8 + length;
  const arrays: Record<string, { data: any; shape: number[] }> = {};
  for (const [name, entry] of Object.entries(header.arrays as Record<string, ArrayEntry>)) {
    const Kind = CONSTRUCTORS[entry.dtype as keyof typeof CONSTRUCTORS];
    if (!Kind) throw new Error(`array ${name}: unknown dtype ${entry.dtype}`);
    const at = start + entry.offset;
    if (at + entry.bytes > buffer.byteLength) throw new Error(`array ${name} is truncated`);
    arrays[name] = { data: new Kind(buffer, at, entry.bytes / Kind.BYTES_PER_ELEMENT),
                     shape: entry.shape };
  }
  return { header, arrays };
}

export function decodeScene(buffer: ArrayBuffer): SceneData {
  const { header, arrays } = decodeBuffer(buffer);
  if (header.kind === "mesh") {
    return {
      kind: "mesh", name: header.name, centre: header.centre, radius: header.radius,
      encloses: header.encloses === true,
      positions: arrays.positions.data as Float32Array,
      normals: arrays.normals.data as Float32Array,
      indices: arrays.indices.data as Uint32Array,
    };
  }
  if (header.kind === "volume") {
    const [nz, ny, nx] = arrays.texels.shape;
    return {
      kind: "volume", name: header.name, dims: [nx, ny, nz],
      texels: arrays.texels.data as Uint16Array, valueRange: header.value_range,
      spacing: header.spacing, texToObject: header.tex_to_object,
    };
  }
  throw new Error(`unknown scene kind ${header.kind}`);
}
