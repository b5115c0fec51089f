// What the volume pass needs beside the texels, computed on the CPU as stipple/volume/ (field.py, mapping.py)
// computes it: the texel histogram and percentiles, the brick min/max grid of empty-space
// skipping, the scalar mapping (window, iso, ranges, the dvr ramp), which bricks rays sample,
// the box around what may be drawn and its bounding sphere, and the blurred copy normals are
// taken from. Volumes from `stipple view` arrive normalised by stipple.volume.prepare_field;
// NRRD files dropped on the page are normalised here the same way.
import { boxCorners, transformPoint } from "./camera";
import type { VolumeData } from "./scene";
import { schema } from "./schema";

export const TEXEL_MAX = 65535;
// as Python has them (stipple.viewer.schema): the volume pass and its shader agree on these
export const BRICK_SIZE = schema.constants.BRICK_SIZE;
export const MAX_RANGES = schema.constants.MAX_RANGES;
const FRAMING_CELLS = 64;

export type Range = [number, number, number | null];

export interface VolumeOptions {
  mode: string;
  iso: number | null;
  window: [number, number] | null;
  ranges: Range[];
  opacity: number;
  step: number;
  smooth: number;
  composite: boolean;
}

export interface ScalarMapping {
  mode: string;
  window: [number, number];
  iso: number | null;
  ranges: [number, number, number][];
  ramp: [number, number] | null;
  warnings: string[];
}

export class VolumeField {
  readonly histogram: Float64Array;
  readonly brickMin: Uint16Array;
  readonly brickMax: Uint16Array;
  readonly brickCount: [number, number, number];
  private smoothedBySigma = new Map<number, Uint16Array>();

  constructor(readonly data: VolumeData) {
    this.histogram = new Float64Array(TEXEL_MAX + 1);
    for (const t of data.texels) this.histogram[t]++;
    const grid = brickMinMax(data.texels, data.dims, BRICK_SIZE);
    this.brickMin = grid.lo;
    this.brickMax = grid.hi;
    this.brickCount = grid.count;
  }

  get dims() { return this.data.dims; }

  toTexel(value: number): number {
    if (!Number.isFinite(value)) return Math.sign(value) * 1e30;
    const [lo, hi] = this.data.valueRange;
    return (value - lo) / (hi - lo);
  }

  toValue(texel: number): number {
    const [lo, hi] = this.data.valueRange;
    return lo + texel * (hi - lo);
  }

  percentile(q: number): number {
    const total = this.data.texels.length;
    const wanted = (q / 100) * total;
    let cumulative = 0;
    for (let i = 0; i <= TEXEL_MAX; i++) {
      cumulative += this.histogram[i];
      if (cumulative >= wanted) return this.toValue(i / TEXEL_MAX);
    }
    return this.toValue(1);
  }

  smoothed(sigma: number): Uint16Array {
    let out = this.smoothedBySigma.get(sigma);
    if (!out) {
      out = gaussianBlur(this.data.texels, this.data.dims, sigma);
      this.smoothedBySigma.set(sigma, out);
    }
    return out;
  }
}

// volume.py _window_reduce along one axis: per block of ``size``, the extreme over the block
// and one voxel either side (what trilinear taps and central differences can touch).
function windowReduce(a: Uint16Array, shape: number[], axis: number, size: number,
                      reduce: (x: number, y: number) => number): { out: Uint16Array; shape: number[] } {
  const n = shape[axis];
  const blocks = Math.ceil(n / size);
  const outShape = shape.slice();
  outShape[axis] = blocks;
  const out = new Uint16Array(outShape[0] * outShape[1] * outShape[2]);
  const strides = [shape[1] * shape[2], shape[2], 1];
  const outStrides = [outShape[1] * outShape[2], outShape[2], 1];
  const others = [0, 1, 2].filter((d) => d !== axis);
  for (let i = 0; i < shape[others[0]]; i++) {
    for (let j = 0; j < shape[others[1]]; j++) {
      const base = i * strides[others[0]] + j * strides[others[1]];
      const outBase = i * outStrides[others[0]] + j * outStrides[others[1]];
      for (let b = 0; b < blocks; b++) {
        const first = Math.max(0, b * size - 1);
        const last = Math.min(n - 1, b * size + size);
        let value = a[base + first * strides[axis]];
        for (let k = first + 1; k <= last; k++) value = reduce(value, a[base + k * strides[axis]]);
        out[outBase + b * outStrides[axis]] = value;
      }
    }
  }
  return { out, shape: outShape };
}

export function brickMinMax(texels: Uint16Array, dims: [number, number, number], size: number) {
  let lo = { out: texels, shape: [dims[2], dims[1], dims[0]] };
  let hi = lo;
  for (let axis = 0; axis < 3; axis++) {
    lo = windowReduce(lo.out, lo.shape, axis, size, Math.min);
    hi = windowReduce(hi.out, hi.shape, axis, size, Math.max);
  }
  return { lo: lo.out, hi: hi.out, count: [lo.shape[2], lo.shape[1], lo.shape[0]] as
           [number, number, number] };
}

// volume.py gaussian_blur: scipy's gaussian_filter (truncate 2.5, edges repeated), back to
// 16-bit texels.
export function gaussianBlur(texels: Uint16Array, dims: [number, number, number],
                             sigma: number): Uint16Array {
  const radius = Math.floor(2.5 * sigma + 0.5);
  const weights: number[] = [];
  for (let x = -radius; x <= radius; x++) weights.push(Math.exp(-0.5 * (x * x) / (sigma * sigma)));
  const total = weights.reduce((s, w) => s + w, 0);
  const kernel = weights.map((w) => w / total);
  const [nx, ny, nz] = dims;
  const shape = [nz, ny, nx];
  const strides = [ny * nx, nx, 1];
  let current = Float32Array.from(texels);
  for (let axis = 0; axis < 3; axis++) {
    const next = new Float32Array(current.length);
    const n = shape[axis], stride = strides[axis];
    for (let index = 0; index < current.length; index++) {
      const coordinate = Math.floor(index / stride) % n;
      let sum = 0;
      for (let k = -radius; k <= radius; k++) {
        const c = Math.min(n - 1, Math.max(0, coordinate + k));
        sum += kernel[k + radius] * current[index + (c - coordinate) * stride];
      }
      next[index] = sum;
    }
    current = next;
  }
  const out = new Uint16Array(current.length);
  for (let i = 0; i < current.length; i++) out[i] = Math.min(TEXEL_MAX, Math.max(0, Math.round(current[i])));
  return out;
}

const fmt = (v: number) => String(Number(v.toPrecision(6)));

// volume.py resolve_mapping
export function resolveMapping(options: VolumeOptions, field: VolumeField): ScalarMapping {
  const warnings: string[] = [];
  let window: [number, number];
  if (options.window) {
    window = options.window;
  } else {
    let lo = field.percentile(1), hi = field.percentile(99);
    if (!(hi > lo)) [lo, hi] = field.data.valueRange;
    window = [lo, hi];
  }
  const ranges = options.ranges.map(([lo, hi, a]) => [lo, hi, a ?? options.opacity] as
                                    [number, number, number]);
  let iso = options.iso;
  let rangesUsed: [number, number][] = [];
  const [valueLo, valueHi] = field.data.valueRange;
  if (options.mode === "iso") {
    if (iso !== null && ranges.length && !ranges.some(([lo, hi]) => lo <= iso! && iso! <= hi)) {
      throw new Error(`iso ${fmt(iso)} lies outside every range: it would draw nothing`);
    }
    if (iso === null && !ranges.length) iso = 0.5 * (window[0] + window[1]);
    rangesUsed = iso !== null ? [[iso, Infinity]] : ranges.map(([lo, hi]) => [lo, hi]);
    if (iso !== null && !(valueLo < iso && iso <= valueHi)) {
      warnings.push(`iso ${fmt(iso)} is outside the data's values ${fmt(valueLo)}..${fmt(valueHi)}`);
    }
  }
  let ramp: [number, number] | null = null;
  if (options.mode === "dvr") {
    if (!ranges.length) ramp = [0.5 * (window[0] + window[1]), window[1]];
    rangesUsed = ranges.length ? ranges.map(([lo, hi]) => [lo, hi]) : [[ramp![0], Infinity]];
  }
  if (!rangesUsed.some(([lo, hi]) => lo <= valueHi && hi >= valueLo)) {
    warnings.push(`no voxel value lies in the chosen ranges (the data spans ${fmt(valueLo)}..${fmt(valueHi)})`);
  }
  return { mode: options.mode, window, iso, ranges, ramp, warnings };
}

export function texelRanges(mapping: ScalarMapping, field: VolumeField): [number, number, number][] | null {
  if (mapping.ramp !== null) return null;
  if (mapping.mode === "iso" && mapping.iso !== null) return [[field.toTexel(mapping.iso), 1e30, 1]];
  return mapping.ranges.map(([lo, hi, a]) => [field.toTexel(lo), field.toTexel(hi), a]);
}

export function texelRamp(mapping: ScalarMapping, field: VolumeField): [number, number] {
  const [lo, hi] = mapping.ramp ?? mapping.window;
  return [field.toTexel(lo), field.toTexel(hi)];
}

// volume.py _touching: per cell, (may hold something drawn, wholly inside the ranges)
function touching(lo: Uint16Array, hi: Uint16Array, field: VolumeField, mapping: ScalarMapping) {
  const spans = texelRanges(mapping, field);
  const touches = new Uint8Array(lo.length), inside = new Uint8Array(lo.length);
  const rampLo = spans === null ? texelRamp(mapping, field)[0] : 0;
  for (let i = 0; i < lo.length; i++) {
    const l = lo[i] / TEXEL_MAX, h = hi[i] / TEXEL_MAX;
    if (spans === null) {
      touches[i] = h > rampLo ? 1 : 0;
      continue;
    }
    for (const [rl, rh] of spans) {
      if (h >= rl && l <= rh) touches[i] = 1;
      if (l >= rl && h <= rh) inside[i] = 1;
    }
  }
  return { touches, inside };
}

// volume.py occupancy: 255 where rays must sample a brick
export function occupancy(field: VolumeField, mapping: ScalarMapping): Uint8Array {
  const { touches, inside } = touching(field.brickMin, field.brickMax, field, mapping);
  const out = new Uint8Array(touches.length);
  for (let i = 0; i < out.length; i++) {
    const sampled = mapping.mode === "iso" ? touches[i] && !inside[i] : touches[i];
    out[i] = sampled ? 255 : 0;
  }
  return out;
}

// volume.py drawn_extent: the texture-space box around what may be drawn, and the object-space
// points whose bounding sphere frames the view.
export function drawnExtent(field: VolumeField, mapping: ScalarMapping) {
  const dims = field.dims;
  const cell = Math.max(1, Math.ceil(Math.max(...dims) / FRAMING_CELLS));
  const grid = cell === BRICK_SIZE ? { lo: field.brickMin, hi: field.brickMax, count: field.brickCount }
    : brickMinMax(field.data.texels, dims, cell);
  const { touches } = touching(grid.lo, grid.hi, field, mapping);
  const [cx, cy] = grid.count;
  // cell corners of the drawn cells, each corner once (a corner is shared by up to 8 cells)
  const seen = new Set<number>();
  let corners: number[][] = [];
  for (let i = 0; i < touches.length; i++) {
    if (!touches[i]) continue;
    const x = i % cx, y = Math.floor(i / cx) % cy, z = Math.floor(i / (cx * cy));
    for (let o = 0; o < 8; o++) {
      const c = [x + (o & 1), y + ((o >> 1) & 1), z + ((o >> 2) & 1)];
      const key = (c[2] * (cy + 1) + c[1]) * (cx + 1) + c[0];
      if (seen.has(key)) continue;
      seen.add(key);
      corners.push(c.map((v, a) => Math.min(1, Math.max(0, (v * cell) / dims[a]))));
    }
  }
  if (!corners.length) corners = boxCorners([0, 0, 0], [1, 1, 1]).map((c) => c.slice(0, 3));
  const extent = (list: number[][]) => {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const p of list) for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); }
    return [lo, hi];
  };
  const box = extent(corners) as [number[], number[]];
  const points = corners.map((c) => transformPoint(field.data.texToObject, c).slice(0, 3));
  const [lo, hi] = extent(points);
  const centre = lo.map((v, a) => 0.5 * (v + hi[a]));
  let radius = 1e-6;
  for (const p of points) radius = Math.max(radius, Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]));
  return { box, centre, radius };
}

// -- reading option text as volume.py's parsers do ----------------------------------------

function spanNumber(text: string, what: string): number {
  const value = Number(text);
  if (text.trim() === "" || Number.isNaN(value)) throw new Error(`${what} must be LO:HI with numbers, got '${text}'`);
  return value;
}

export function parseSpan(text: string, what: string, openEnds: boolean): [number, number] {
  const parts = text.split(":");
  if (parts.length !== 2) throw new Error(`${what} must be LO:HI, got '${text}'`);
  const [a, b] = parts.map((p) => p.trim());
  const lo = openEnds && a === "" ? -Infinity : spanNumber(a, what);
  const hi = openEnds && b === "" ? Infinity : spanNumber(b, what);
  if (!(lo < hi)) throw new Error(`${what} must have LO < HI, got '${text}'`);
  return [lo, hi];
}

export function parseRanges(text: string): Range[] {
  const items = text.split(/[\s,]+/).filter(Boolean);
  if (items.length > MAX_RANGES) throw new Error(`at most ${MAX_RANGES} ranges, got ${items.length}`);
  return items.map((item) => {
    const [span, alpha] = item.split("=");
    let opacity: number | null = null;
    if (alpha !== undefined) {
      opacity = Number(alpha);
      if (!(opacity >= 0 && opacity <= 1)) throw new Error(`range opacity must be 0..1, got '${alpha}'`);
    }
    const [lo, hi] = parseSpan(span, "range", true);
    return [lo, hi, opacity];
  });
}
