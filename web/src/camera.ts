// Framing, orbit and projection: stipple/camera.py frame(), for the same picture from the same
// Camera fields. Matrices are row-major arrays of 16 numbers, as numpy writes them.
export type Mat4 = number[];
export type Vec3 = [number, number, number];

export interface CameraParams {
  view: [number, number];
  up: string;
  zoom: number;
  fov: number;
  projection: string;
  size: [number, number];
}

export interface Framing {
  modelView: Mat4;
  projection: Mat4;
  pixelsPerUnit: number;
  near: number;
  far: number;
}

const UP_ROTATIONS: Record<string, number[]> = {
  y: [1, 0, 0, 0, 1, 0, 0, 0, 1],
  z: [1, 0, 0, 0, 0, 1, 0, -1, 0],
  x: [0, -1, 0, 1, 0, 0, 0, 0, 1],
};

export function identity(): Mat4 {
  return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
}

export function multiply(a: Mat4, b: Mat4): Mat4 {
  const out = new Array(16).fill(0);
  for (let i = 0; i < 4; i++) {
    for (let j = 0; j < 4; j++) {
      let sum = 0;
      for (let k = 0; k < 4; k++) sum += a[i * 4 + k] * b[k * 4 + j];
      out[i * 4 + j] = sum;
    }
  }
  return out;
}

export function transformPoint(m: Mat4, p: number[]): number[] {
  const w = p.length > 3 ? p[3] : 1;
  return [0, 1, 2, 3].map((i) => m[i * 4] * p[0] + m[i * 4 + 1] * p[1] + m[i * 4 + 2] * p[2]
    + m[i * 4 + 3] * w);
}

export function translation(t: number[]): Mat4 {
  const m = identity();
  m[3] = t[0]; m[7] = t[1]; m[11] = t[2];
  return m;
}

function rotation3(r: number[]): Mat4 {
  return [r[0], r[1], r[2], 0, r[3], r[4], r[5], 0, r[6], r[7], r[8], 0, 0, 0, 0, 1];
}

const sub = (a: number[], b: number[]): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a: number[], b: number[]): Vec3 =>
  [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a: number[]) => Math.hypot(a[0], a[1], a[2]);
const scaled = (a: number[], s: number): Vec3 => [a[0] * s, a[1] * s, a[2] * s];

export function lookAt(eye: Vec3, target: Vec3, up: Vec3): Mat4 {
  const forward = scaled(sub(target, eye), 1 / norm(sub(target, eye)));
  let side = cross(forward, up);
  if (norm(side) < 1e-6) side = cross(forward, [0, 0, -1]); // looking along up
  side = scaled(side, 1 / norm(side));
  const trueUp = cross(side, forward);
  const rows = [side, trueUp, scaled(forward, -1)];
  const view = identity();
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) view[i * 4 + j] = rows[i][j];
    view[i * 4 + 3] = -(rows[i][0] * eye[0] + rows[i][1] * eye[1] + rows[i][2] * eye[2]);
  }
  return view;
}

export function perspective(fovyDeg: number, aspect: number, near: number, far: number): Mat4 {
  const f = 1 / Math.tan((fovyDeg * Math.PI) / 180 / 2);
  const m = new Array(16).fill(0);
  m[0] = f / aspect; m[5] = f;
  m[10] = (far + near) / (near - far); m[11] = (2 * far * near) / (near - far);
  m[14] = -1;
  return m;
}

export function orthographic(halfW: number, halfH: number, near: number, far: number): Mat4 {
  const m = identity();
  m[0] = 1 / halfW; m[5] = 1 / halfH;
  m[10] = -2 / (far - near); m[11] = -(far + near) / (far - near);
  return m;
}

// The distance at which the bounding sphere just fits a perspective view (zoom 1).
export function fitDistance(camera: CameraParams, radius: number): number {
  const aspect = camera.size[0] / camera.size[1];
  const halfFovy = ((camera.fov * Math.PI) / 180) / 2;
  const halfFovx = Math.atan(Math.tan(halfFovy) * aspect);
  return radius / Math.sin(Math.min(halfFovy, halfFovx));
}

export function viewDirection(view: [number, number]): Vec3 {
  const az = (view[0] * Math.PI) / 180, el = (view[1] * Math.PI) / 180;
  return [Math.sin(az) * Math.cos(el), Math.sin(el), Math.cos(az) * Math.cos(el)];
}

// The object's frame: up axis turned to +y, bounding sphere centred at the origin.
export function modelMatrix(up: string, centre: number[]): Mat4 {
  return multiply(rotation3(UP_ROTATIONS[up]), translation(scaled(centre, -1)));
}

// camera.py frame(). ``pan`` moves the orbit's centre off the object's, in the object's
// frame (three.js OrbitControls' target): something no Camera field says, so a panned view is
// the viewer's alone.
export function frame(camera: CameraParams, centre: number[], radiusIn: number,
                      pan: Vec3 = [0, 0, 0]): Framing {
  const radius = Math.max(radiusIn, 1e-9);
  const [width, height] = camera.size;
  const aspect = width / height;
  const model = modelMatrix(camera.up, centre);
  const direction = viewDirection(camera.view);
  let distance: number, pixelsPerUnit: number;
  let fitHalfH = 0;
  const halfFovy = ((camera.fov * Math.PI) / 180) / 2;
  if (camera.projection === "perspective") {
    const fit = fitDistance(camera, radius);
    distance = fit / camera.zoom;
    pixelsPerUnit = height / (2 * fit * Math.tan(halfFovy));
  } else {
    fitHalfH = radius / Math.min(1, aspect);
    distance = 3 * radius;
    pixelsPerUnit = height / (2 * fitHalfH);
  }
  let view = lookAt(scaled(direction, distance), [0, 0, 0], [0, 1, 0]);
  let objectDistance = distance;
  if (pan[0] !== 0 || pan[1] !== 0 || pan[2] !== 0) {
    // orbiting about ``pan``: the eye keeps its offset from it, the view its rotation
    view = lookAt(scaled(direction, distance).map((v, i) => v + pan[i]) as Vec3, pan,
                  [0, 1, 0]);
    objectDistance = -transformPoint(view, [0, 0, 0])[2];
  }
  let near: number, far: number, projection: Mat4;
  if (camera.projection === "perspective") {
    near = Math.max(objectDistance - radius, radius * 1e-3);
    far = objectDistance + radius;
    projection = perspective(camera.fov, aspect, near, far);
  } else {
    const halfH = fitHalfH / camera.zoom;
    near = objectDistance - radius;
    far = objectDistance + radius;
    projection = orthographic(halfH * aspect, halfH, near, far);
  }
  return { modelView: multiply(view, model), projection, pixelsPerUnit, near, far };
}

export function invert(m: Mat4): Mat4 {
  // Gauss-Jordan on a 4x4: the matrices here are well conditioned (rigid motions, projections)
  const a = m.slice();
  const inv = identity();
  for (let c = 0; c < 4; c++) {
    let pivot = c;
    for (let r = c + 1; r < 4; r++) if (Math.abs(a[r * 4 + c]) > Math.abs(a[pivot * 4 + c])) pivot = r;
    for (let k = 0; k < 4; k++) {
      [a[c * 4 + k], a[pivot * 4 + k]] = [a[pivot * 4 + k], a[c * 4 + k]];
      [inv[c * 4 + k], inv[pivot * 4 + k]] = [inv[pivot * 4 + k], inv[c * 4 + k]];
    }
    const p = a[c * 4 + c];
    for (let k = 0; k < 4; k++) { a[c * 4 + k] /= p; inv[c * 4 + k] /= p; }
    for (let r = 0; r < 4; r++) {
      if (r === c) continue;
      const f = a[r * 4 + c];
      for (let k = 0; k < 4; k++) { a[r * 4 + k] -= f * a[c * 4 + k]; inv[r * 4 + k] -= f * inv[c * 4 + k]; }
    }
  }
  return inv;
}

export function upper3(m: Mat4): number[] {
  return [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]];
}

export function invert3(m: number[]): number[] {
  const [a, b, c, d, e, f, g, h, i] = m;
  const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * B + c * C;
  return [A / det, -(b * i - c * h) / det, (b * f - c * e) / det,
    B / det, (a * i - c * g) / det, -(a * f - c * d) / det,
    C / det, -(a * h - b * g) / det, (a * e - b * d) / det];
}

export function transpose3(m: number[]): number[] {
  return [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]];
}

export function multiply3(a: number[], b: number[]): number[] {
  const out = new Array(9).fill(0);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) {
    out[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  }
  return out;
}

// The eight corners of the box [lo, hi] (camera.py box_corners).
export function boxCorners(lo: number[], hi: number[]): number[][] {
  const out: number[][] = [];
  for (const x of [lo[0], hi[0]]) for (const y of [lo[1], hi[1]]) for (const z of [lo[2], hi[2]]) {
    out.push([x, y, z, 1]);
  }
  return out;
}
