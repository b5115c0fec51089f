// The solid noise textures, made by Python (stipple.noise) and never by the page: the same
// seed draws the same dots as `stipple render`. `stipple view` computes any resolution and
// seed; a static page ships the default seed at the resolutions up to 128.
import * as THREE from "three";
import { decodeBuffer } from "./scene";

export interface NoiseTextures {
  res: number;
  seed: number;
  noise: THREE.Data3DTexture; // 8-bit levels, REPEAT
  cdf: THREE.DataTexture;     // CDF of the linearly filtered values (lib/noise.glsl)
  cdfSize: number;
}

const cache = new Map<string, Promise<NoiseTextures>>();

export class NoiseUnavailable extends Error {}

async function fetchNoise(res: number, seed: number, served: boolean): Promise<NoiseTextures> {
  const url = served ? `api/noise/${res}-${seed}.stpl` : `data/noise-${res}-${seed}.stpl`;
  const response = await fetch(url);
  if (!response.ok) {
    throw new NoiseUnavailable(served
      ? `noise N=${res}, seed ${seed}: the server answered ${response.status}`
      : `noise N=${res}, seed ${seed} is not shipped with this page (it has seed 0 at N 8 to 128): `
        + "start it with `stipple view` for any seed and resolution");
  }
  const { header, arrays } = decodeBuffer(await response.arrayBuffer());
  if (header.kind !== "noise" || header.res !== res || header.seed !== seed) {
    throw new Error(`${url} holds the wrong noise`);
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
  return { res, seed, noise, cdf, cdfSize: table.length };
}

export function noiseTextures(res: number, seed: number, served: boolean): Promise<NoiseTextures> {
  const key = `${res}-${seed}-${served}`;
  let entry = cache.get(key);
  if (!entry) {
    entry = fetchNoise(res, seed, served);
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
