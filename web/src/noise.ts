// The solid noise textures of texel dots, made by Python (stipple.noise) and never by the page:
// the same kind and seed draw the same dots as `stipple render`. `stipple view` computes any
// resolution and seed; a static page ships the default seed, white and blue, at the
// resolutions up to 128.
import * as THREE from "three";
import { decodeBuffer } from "./scene";

export interface NoiseTextures {
  kind: string;
  res: number;
  seed: number;
  noise: THREE.Data3DTexture; // 8-bit levels, REPEAT
  cdf: THREE.DataTexture;     // CDF of the linearly filtered values (lib/noise.glsl)
  cdfSize: number;
}

const cache = new Map<string, Promise<NoiseTextures>>();

export class NoiseUnavailable extends Error {}

// A buffer Python made for the page (stipple/viewer/scene.py): from `stipple view`'s API, or
// shipped beside a static page under the same name. ``what`` says what it is in messages.
export async function fetchData(name: string, served: boolean, what: string, shipped: string)
    : Promise<ReturnType<typeof decodeBuffer>> {
  const url = `${served ? "api" : "data"}/${name}`;
  const response = await fetch(url);
  if (!response.ok) {
    throw new NoiseUnavailable(served
      ? `${what}: the server answered ${response.status}`
        + (response.status >= 500 ? ` (${(await response.text()).trim()})` : "")
      : `${what} is not shipped with this page (it has ${shipped}): `
        + "start it with `stipple view` for any seed");
  }
  return decodeBuffer(await response.arrayBuffer());
}

async function fetchNoise(kind: string, res: number, seed: number, served: boolean)
    : Promise<NoiseTextures> {
  const name = `noise-${kind}-${res}-${seed}.stpl`; // scene.py noise_name
  const { header, arrays } = await fetchData(name, served, `${kind} noise N=${res}, seed ${seed}`,
                                             "seed 0 at N 8 to 128");
  if (header.kind !== "noise" || header.noise !== kind || header.res !== res || header.seed !== seed) {
    throw new Error(`${name} holds the wrong noise`);
  }
  const noise = new THREE.Data3DTexture(arrays.levels.data as Uint8Array, res, res, res);
  noise.format = THREE.RedFormat;
  noise.type = THREE.UnsignedByteType;
  noise.wrapS = noise.wrapT = noise.wrapR = THREE.RepeatWrapping;
  noise.minFilter = noise.magFilter = THREE.NearestFilter;
  noise.unpackAlignment = 1;
  noise.needsUpdate = true;
  const table = arrays.cdf.data as Float32Array;
  const cdf = new THREE.DataTexture(table, table.length, 1, THREE.RedFormat, THREE.FloatType);
  cdf.minFilter = cdf.magFilter = THREE.LinearFilter;
  cdf.wrapS = cdf.wrapT = THREE.ClampToEdgeWrapping;
  cdf.needsUpdate = true;
  return { kind, res, seed, noise, cdf, cdfSize: table.length };
}

export function noiseTextures(kind: string, res: number, seed: number, served: boolean)
    : Promise<NoiseTextures> {
  const key = `${kind}-${res}-${seed}-${served}`;
  let entry = cache.get(key);
  if (!entry) {
    entry = fetchNoise(kind, res, seed, served);
    entry.catch(() => cache.delete(key));
    cache.set(key, entry);
  }
  return entry;
}

// nearest or linear filtering of the one texture, as noise.py noise_textures sets it
export function setNoiseFilter(textures: NoiseTextures, linear: boolean): void {
  const filter = linear ? THREE.LinearFilter : THREE.NearestFilter;
  if (textures.noise.minFilter !== filter) {
    textures.noise.minFilter = textures.noise.magFilter = filter;
    textures.noise.needsUpdate = true;
  }
}
