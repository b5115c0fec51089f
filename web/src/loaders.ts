// Files dropped on the page or opened with the file button: meshes through three.js's loaders
// (OFF by a small reader of its own), NRRD volumes by a reader that places them as
// io/nrrd_format.py does. Each is brought to the same terms as the Python loaders: mesh
// positions scaled uniformly into the unit cube, smooth unit normals; volume texels normalised
// to 16 bits and placed in the unit cube. Anything that cannot be read throws, with a message
// for the page, and the caller keeps the model it has.
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OBJLoader } from "three/examples/jsm/loaders/OBJLoader.js";
import { PLYLoader } from "three/examples/jsm/loaders/PLYLoader.js";
import { STLLoader } from "three/examples/jsm/loaders/STLLoader.js";
import { decompressSync } from "three/examples/jsm/libs/fflate.module.js";
import { mergeVertices } from "three/examples/jsm/utils/BufferGeometryUtils.js";
import { boxCorners, multiply, transformPoint } from "./camera";
import type { MeshData, SceneData, VolumeData } from "./scene";
import { TEXEL_MAX } from "./volume";

export const MESH_SUFFIXES = [".obj", ".ply", ".stl", ".off", ".gltf", ".glb"];
export const VOLUME_SUFFIXES = [".nrrd"];

export class InputError extends Error {}

export function suffixOf(name: string): string {
  const dot = name.lastIndexOf(".");
  return dot < 0 ? "" : name.slice(dot).toLowerCase();
}

export async function loadFile(name: string, buffer: ArrayBuffer): Promise<SceneData> {
  const suffix = suffixOf(name);
  try {
    if (suffix === ".nrrd") return readNrrd(name, buffer);
    if (!MESH_SUFFIXES.includes(suffix)) {
      throw new InputError(`unknown format '${suffix || "(no suffix)"}' for ${name} (known: `
        + `${[...MESH_SUFFIXES, ...VOLUME_SUFFIXES].map((s) => s.slice(1)).join(" ")})`);
    }
    const triangles = await readTriangles(suffix, buffer);
    return normaliseMesh(triangles, name);
  } catch (error) {
    if (error instanceof InputError) throw error;
    const detail = String((error as Error)?.message ?? error).split("\n")[0];
    throw new InputError(`cannot read ${name}: corrupt or truncated ${suffix.slice(1).toUpperCase()} file (${detail})`);
  }
}

// Positions of every triangle's corners, with the file's node transforms applied.
async function readTriangles(suffix: string, buffer: ArrayBuffer): Promise<Float32Array> {
  let geometries: THREE.BufferGeometry[] = [];
  if (suffix === ".ply") geometries = [new PLYLoader().parse(buffer)];
  else if (suffix === ".stl") geometries = [new STLLoader().parse(buffer)];
  else if (suffix === ".off") geometries = [readOff(new TextDecoder().decode(buffer))];
  else if (suffix === ".obj") geometries = meshesOf(new OBJLoader().parse(new TextDecoder().decode(buffer)));
  else {
    const gltf = await new Promise<any>((resolve, reject) =>
      new GLTFLoader().parse(buffer, "", resolve, reject));
    geometries = meshesOf(gltf.scene);
  }
  const parts = geometries.map((g) => (g.index ? g.toNonIndexed() : g).getAttribute("position"))
    .filter((p) => p && p.count >= 3);
  const total = parts.reduce((n, p) => n + Math.floor(p.count / 3) * 9, 0);
  const out = new Float32Array(total);
  let at = 0;
  for (const p of parts) {
    for (let i = 0; i < Math.floor(p.count / 3) * 3; i++) {
      out[at++] = p.getX(i); out[at++] = p.getY(i); out[at++] = p.getZ(i);
    }
  }
  return out;
}

function meshesOf(root: THREE.Object3D): THREE.BufferGeometry[] {
  root.updateMatrixWorld(true);
  const out: THREE.BufferGeometry[] = [];
  root.traverse((node) => {
    const mesh = node as THREE.Mesh;
    if (mesh.isMesh && mesh.geometry?.getAttribute("position")) {
      out.push(mesh.geometry.clone().applyMatrix4(mesh.matrixWorld));
    }
  });
  return out;
}

// OFF: "OFF", counts, one vertex a line, then one polygon a line (fanned into triangles;
// colours after a face's indices are skipped).
export function readOff(text: string): THREE.BufferGeometry {
  const lines = text.split(/\r?\n/).map((l) => l.replace(/#.*/, "").trim()).filter(Boolean);
  let at = 0;
  const line = () => {
    if (at >= lines.length) throw new Error("the file ends early");
    return lines[at++].split(/\s+/);
  };
  let first = line();
  if (!/^C?N?OFF$/.test(first[0])) throw new Error("no OFF header");
  first = first.length > 1 ? first.slice(1) : line();
  const [vertexCount, faceCount] = [Number(first[0]), Number(first[1])];
  if (!Number.isInteger(vertexCount) || !Number.isInteger(faceCount) || vertexCount < 0 || faceCount < 0) {
    throw new Error("bad vertex or face count");
  }
  const vertices = new Float32Array(vertexCount * 3);
  for (let v = 0; v < vertexCount; v++) {
    const xyz = line();
    for (let a = 0; a < 3; a++) vertices[v * 3 + a] = Number(xyz[a]);
  }
  const indices: number[] = [];
  for (let f = 0; f < faceCount; f++) {
    const tokens = line().map(Number);
    const face = tokens.slice(1, 1 + tokens[0]);
    if (face.length !== tokens[0] || face.some((i) => !Number.isInteger(i) || i < 0 || i >= vertexCount)) {
      throw new Error("a face refers to a vertex that does not exist");
    }
    for (let k = 1; k + 1 < face.length; k++) indices.push(face[0], face[k], face[k + 1]);
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(vertices, 3));
  geometry.setIndex(indices);
  return geometry;
}

// io/mesh.py _to_mesh_data: checks, duplicate corners merged (STL stores every triangle on its
// own), smooth normals, positions into the unit cube, the bounding sphere about the box centre.
export function normaliseMesh(corners: Float32Array, where: string): MeshData {
  if (corners.length === 0) throw new InputError(`${where}: the mesh is empty (no triangles)`);
  let bad = 0;
  for (let i = 0; i < corners.length; i += 3) {
    if (!Number.isFinite(corners[i]) || !Number.isFinite(corners[i + 1]) || !Number.isFinite(corners[i + 2])) bad++;
  }
  if (bad) throw new InputError(`${where}: ${bad} vertices have NaN or infinite coordinates`);
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < corners.length; i++) {
    lo[i % 3] = Math.min(lo[i % 3], corners[i]);
    hi[i % 3] = Math.max(hi[i % 3], corners[i]);
  }
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  if (!(extent > 0)) throw new InputError(`${where}: the mesh is degenerate (all its vertices are one point)`);
  let geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(corners, 3));
  geometry = mergeVertices(geometry, extent * 1e-7);
  // drop triangles without area, as trimesh's processing does
  const position = geometry.getAttribute("position");
  const index = geometry.getIndex()!;
  const kept: number[] = [];
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  for (let t = 0; t < index.count; t += 3) {
    const [i, j, k] = [index.getX(t), index.getX(t + 1), index.getX(t + 2)];
    a.fromBufferAttribute(position, i); b.fromBufferAttribute(position, j); c.fromBufferAttribute(position, k);
    if (b.sub(a).cross(c.sub(a)).lengthSq() > 0) kept.push(i, j, k);
  }
  if (!kept.length) throw new InputError(`${where}: the mesh is degenerate (its triangles have no area)`);
  geometry.setIndex(kept);
  geometry.computeVertexNormals();
  const count = position.count;
  const positions = new Float32Array(count * 3);
  for (let i = 0; i < count * 3; i++) positions[i] = (position.array[i] - lo[i % 3]) / extent;
  const normals = Float32Array.from(geometry.getAttribute("normal").array as Float32Array);
  const pLo = [Infinity, Infinity, Infinity], pHi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < positions.length; i++) {
    pLo[i % 3] = Math.min(pLo[i % 3], positions[i]);
    pHi[i % 3] = Math.max(pHi[i % 3], positions[i]);
  }
  const centre = pLo.map((v, i) => (v + pHi[i]) / 2);
  let radius = 1e-6;
  for (let i = 0; i < positions.length; i += 3) {
    radius = Math.max(radius, Math.hypot(positions[i] - centre[0], positions[i + 1] - centre[1], positions[i + 2] - centre[2]));
  }
  // whether it encloses a solid is left unchecked here (stipple view's Python loader checks):
  // drawn two-sided, which is right for any mesh
  return { kind: "mesh", name: where, positions, normals, indices: Uint32Array.from(kept), centre, radius,
           encloses: false };
}

// -- NRRD ---------------------------------------------------------------------------------

const TO_LPS_SIGNS: Record<string, number[]> = {
  "left-posterior-superior": [1, 1, 1], lps: [1, 1, 1],
  "right-anterior-superior": [-1, -1, 1], ras: [-1, -1, 1],
  "left-anterior-superior": [1, -1, 1], las: [1, -1, 1],
  "scanner-xyz": [1, 1, 1], "3d-right-handed": [1, 1, 1], "3d-left-handed": [1, 1, 1],
};

const NRRD_TYPES: Record<string, [string, number]> = {
  "signed char": ["Int8", 1], int8: ["Int8", 1], int8_t: ["Int8", 1],
  uchar: ["Uint8", 1], "unsigned char": ["Uint8", 1], uint8: ["Uint8", 1], uint8_t: ["Uint8", 1],
  short: ["Int16", 2], "short int": ["Int16", 2], "signed short": ["Int16", 2], int16: ["Int16", 2], int16_t: ["Int16", 2],
  ushort: ["Uint16", 2], "unsigned short": ["Uint16", 2], uint16: ["Uint16", 2], uint16_t: ["Uint16", 2],
  int: ["Int32", 4], "signed int": ["Int32", 4], int32: ["Int32", 4], int32_t: ["Int32", 4],
  uint: ["Uint32", 4], "unsigned int": ["Uint32", 4], uint32: ["Uint32", 4], uint32_t: ["Uint32", 4],
  float: ["Float32", 4], double: ["Float64", 8],
};

const vector = (text: string) => (text.match(/\(([^)]*)\)/g) ?? []).map(
  (v) => v.slice(1, -1).split(",").map(Number));

export function readNrrd(name: string, buffer: ArrayBuffer): VolumeData {
  const bytes = new Uint8Array(buffer);
  const head = new TextDecoder("latin1").decode(bytes.subarray(0, Math.min(bytes.length, 65536)));
  if (!head.startsWith("NRRD")) throw new InputError(`${name}: cannot read NRRD: no NRRD magic`);
  const end = head.search(/\r?\n\r?\n/);
  if (end < 0) throw new InputError(`${name}: cannot read NRRD: the header does not end`);
  const fields: Record<string, string> = {};
  for (const line of head.slice(0, end).split(/\r?\n/).slice(1)) {
    if (line.startsWith("#")) continue;
    const at = line.indexOf(": ");
    if (at > 0) fields[line.slice(0, at).trim().toLowerCase()] = line.slice(at + 2).trim();
  }
  const fail = (what: string): never => { throw new InputError(`${name}: cannot read NRRD: ${what}`); };
  if (fields["data file"] || fields.datafile) fail("detached data files are not read in the page: use `stipple view FILE`");
  const sizes = (fields.sizes ?? "").split(/\s+/).map(Number);
  if (Number(fields.dimension) !== 3 || sizes.length !== 3 || !sizes.every((n) => Number.isInteger(n) && n > 0)) {
    fail("only 3D volumes are drawn");
  }
  const type = NRRD_TYPES[(fields.type ?? "").toLowerCase()];
  if (!type) fail(`unknown type '${fields.type}'`);
  const encoding = (fields.encoding ?? "raw").toLowerCase();
  const headerBytes = new TextEncoder().encode(head.slice(0, end)).length
    + (head.slice(end).match(/^\r?\n\r?\n/)![0].length);
  let data: Uint8Array = bytes.subarray(headerBytes);
  if (encoding === "gzip" || encoding === "gz") data = decompressSync(data);
  else if (encoding !== "raw") fail(`encoding '${encoding}' is not read in the page: use \`stipple view FILE\``);
  const count = sizes[0] * sizes[1] * sizes[2];
  if (data.length < count * type[1]) fail(`the data is truncated (${data.length} of ${count * type[1]} bytes)`);
  const little = (fields.endian ?? "little").toLowerCase() !== "big";
  const view = new DataView(data.buffer, data.byteOffset, count * type[1]);
  const values = new Float64Array(count);
  const get = (view as any)[`get${type[0]}`].bind(view) as (o: number, l: boolean) => number;
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < count; i++) {
    const v = get(i * type[1], little);
    values[i] = v;
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) fail("the volume has values that are not finite");
  if (!(hi > lo)) throw new InputError(`${name}: every voxel has the value ${lo}: nothing to draw`);
  // volume.py _normalised_texels
  const texels = new Uint16Array(count);
  const scale = TEXEL_MAX / (hi - lo);
  for (let i = 0; i < count; i++) texels[i] = Math.min(TEXEL_MAX, Math.max(0, Math.round((values[i] - lo) * scale)));

  const space = fields.space?.toLowerCase();
  const signs = space === undefined ? [1, 1, 1] : TO_LPS_SIGNS[space];
  if (!signs) fail(`space '${fields.space}' is not a 3D space stipple can place`);
  let columns: number[][]; // LPS step of each index axis
  if (fields["space directions"]) {
    const steps = vector(fields["space directions"]);
    if (steps.length !== 3 || steps.some((s) => s.length !== 3 || !s.every(Number.isFinite))) {
      fail("'space directions' must give a 3D vector for each of the 3 axes");
    }
    columns = steps.map((s) => s.map((v, r) => v * signs[r]));
  } else {
    const spacings = (fields.spacings ?? "1 1 1").split(/\s+/).map((s) => (s === "nan" ? 1 : Number(s)));
    columns = [0, 1, 2].map((a) => [0, 1, 2].map((r) => (r === a ? spacings[a] : 0)));
  }
  const spacing = columns.map((c) => Math.hypot(c[0], c[1], c[2])) as [number, number, number];
  if (spacing.some((s) => !(s > 0))) fail("a voxel axis has no length");
  const origin = fields["space origin"] ? vector(fields["space origin"])[0].map((v, r) => v * signs[r]) : [0, 0, 0];
  return {
    kind: "volume", name, dims: [sizes[0], sizes[1], sizes[2]], texels, valueRange: [lo, hi], spacing,
    texToObject: texToObject([sizes[0], sizes[1], sizes[2]], columns, origin),
  };
}

// volume.py _tex_to_object: texture coordinates -> LPS millimetres -> the unit cube
function texToObject(dims: number[], columns: number[][], origin: number[]): number[] {
  const texToIndex = [dims[0], 0, 0, -0.5, 0, dims[1], 0, -0.5, 0, 0, dims[2], -0.5, 0, 0, 0, 1];
  const indexToLps = [
    columns[0][0], columns[1][0], columns[2][0], origin[0],
    columns[0][1], columns[1][1], columns[2][1], origin[1],
    columns[0][2], columns[1][2], columns[2][2], origin[2], 0, 0, 0, 1];
  const texToLps = multiply(indexToLps, texToIndex);
  const corners = boxCorners([0, 0, 0], [1, 1, 1]).map((c) => transformPoint(texToLps, c));
  const low = [0, 1, 2].map((a) => Math.min(...corners.map((c) => c[a])));
  const high = [0, 1, 2].map((a) => Math.max(...corners.map((c) => c[a])));
  const extent = Math.max(...high.map((h, a) => h - low[a]));
  const lpsToObject = [1 / extent, 0, 0, -low[0] / extent, 0, 1 / extent, 0, -low[1] / extent,
    0, 0, 1 / extent, -low[2] / extent, 0, 0, 0, 1];
  return multiply(lpsToObject, texToLps);
}
