// What round dots are drawn with, made by Python and never by the page: the object-space point
// set (stipple/pointset.py point_texels, the RGBA8 texels pointset.point_texture uploads) and
// its tone calibration (stipple/calibration.py measured_table, one table per measured dot
// size). `stipple view` serves any seed; a static page ships seed 0 of both kinds.
import * as THREE from "three";
import { fetchData } from "./noise";
import { schema } from "./schema";

export interface DotTextures {
  points: THREE.Data3DTexture;  // lib/dots.glsl t_points
  density: THREE.DataTexture;   // lib/dot_tone.glsl t_dot_density, for one dot size
}

const SHIPPED = "seed 0 of the blue and white point sets";
const pointCache = new Map<string, Promise<THREE.Data3DTexture>>();
// a table and its [rows, covers] shape (rows: the phases' blocks of tilts)
interface Table { values: Float32Array; shape: [number, number] }
const tableCache = new Map<string, Promise<Table>>();
const densityCache = new Map<string, THREE.DataTexture>();

function cached<T>(cache: Map<string, Promise<T>>, key: string, make: () => Promise<T>): Promise<T> {
  let entry = cache.get(key);
  if (!entry) {
    entry = make();
    entry.catch(() => cache.delete(key));
    cache.set(key, entry);
  }
  return entry;
}

async function fetchPoints(kind: string, seed: number, served: boolean): Promise<THREE.Data3DTexture> {
  const name = `points-${kind}-${seed}.stpl`; // scene.py points_name
  const { header, arrays } = await fetchData(name, served, `the ${kind} point set of seed ${seed}`,
                                             SHIPPED);
  if (header.kind !== "points" || header.noise !== kind || header.seed !== seed) {
    throw new Error(`${name} holds the wrong point set`);
  }
  const [depth, height, width] = arrays.texels.shape;
  const texture = new THREE.Data3DTexture(arrays.texels.data as Uint8Array, width, height, depth);
  texture.format = THREE.RGBAFormat;
  texture.type = THREE.UnsignedByteType;
  texture.colorSpace = THREE.NoColorSpace;
  texture.minFilter = texture.magFilter = THREE.NearestFilter;
  texture.wrapS = texture.wrapT = texture.wrapR = THREE.ClampToEdgeWrapping;
  texture.unpackAlignment = 1;
  texture.needsUpdate = true;
  return texture;
}

export function pointTexture(kind: string, seed: number, served: boolean): Promise<THREE.Data3DTexture> {
  return cached(pointCache, `${kind}-${seed}-${served}`, () => fetchPoints(kind, seed, served));
}

// One measured table, [phase and tilt, cover] float32 (calibration.py table_shape).
function measuredTable(kind: string, seed: number, size: number, served: boolean): Promise<Table> {
  return cached(tableCache, `${kind}-${seed}-${size}-${served}`, async () => {
    const name = `dot-table-${kind}-${seed}-d${size}.stpl`; // scene.py dot_table_name
    const { header, arrays } = await fetchData(
      name, served, `the tone calibration of the ${kind} point set of seed ${seed}`, SHIPPED);
    if (header.kind !== "dot-table" || header.noise !== kind || header.seed !== seed
        || header.dot_pixels !== size) {
      throw new Error(`${name} holds the wrong table`);
    }
    const [rows, covers] = arrays.table.shape;
    return { values: arrays.table.data as Float32Array, shape: [rows, covers] };
  });
}

// calibration.py density_table: for dots of ``dotPixels`` (in the pixels they are drawn at), the
// measured sizes either side, interpolated in log size.
export async function densityTable(kind: string, seed: number, dotPixels: number, served: boolean)
    : Promise<Table> {
  const sizes = schema.constants.CALIBRATION_SIZES;
  const d = Math.min(Math.max(dotPixels, sizes[0]), sizes[sizes.length - 1]);
  const upper = sizes.findIndex((s) => s >= d);
  if (upper === 0 || sizes[upper] === d) return measuredTable(kind, seed, sizes[upper], served);
  const lower = upper - 1;
  const [below, above] = await Promise.all([measuredTable(kind, seed, sizes[lower], served),
                                            measuredTable(kind, seed, sizes[upper], served)]);
  const weight = (Math.log(d) - Math.log(sizes[lower])) / (Math.log(sizes[upper]) - Math.log(sizes[lower]));
  return { values: below.values.map((v, i) => (1 - weight) * v + weight * above.values[i]),
           shape: below.shape };
}

// calibration.py density_texture: the table as a linearly filtered R32F texture, [phase and
// tilt, cover] as rows of covers (lib/dot_tone.glsl dots_per_area reads it).
export async function densityTexture(kind: string, seed: number, dotPixels: number, served: boolean)
    : Promise<THREE.DataTexture> {
  const key = `${kind}-${seed}-${dotPixels}-${served}`;
  const known = densityCache.get(key);
  if (known) return known;
  const { values, shape: [rows, covers] } = await densityTable(kind, seed, dotPixels, served);
  const texture = new THREE.DataTexture(values, covers, rows, THREE.RedFormat, THREE.FloatType);
  texture.colorSpace = THREE.NoColorSpace;
  texture.minFilter = texture.magFilter = THREE.LinearFilter;
  texture.wrapS = texture.wrapT = THREE.ClampToEdgeWrapping;
  texture.needsUpdate = true;
  if (densityCache.size > 32) { // object-scaled dots change size with the zoom: keep a few
    for (const [old, oldTexture] of [...densityCache].slice(0, 16)) {
      oldTexture.dispose();
      densityCache.delete(old);
    }
  }
  densityCache.set(key, texture);
  return texture;
}
