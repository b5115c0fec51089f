// passes/surface_pass.py: one draw of the mesh lights it, samples the solid noise at the
// object position and makes the stipple test (shaders/surface/surface.glsl), into the G-buffer.
import * as THREE from "three";
import { invert, invert3, transformPoint, transpose3, upper3, type Framing } from "../camera";
import type { NoiseTextures } from "../noise";
import type { MeshData } from "../scene";
import { styleDefines, type Style } from "../schema";
import { makeMaterial, setUniforms } from "../shaders";
import { Drawable, lightingUniforms, mat3, mat4, noiseUniforms } from "./common";
import type { GBuffer } from "./gbuffer";

export function meshGeometry(mesh: MeshData): THREE.BufferGeometry {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("a_position", new THREE.BufferAttribute(mesh.positions, 3));
  geometry.setAttribute("a_normal", new THREE.BufferAttribute(mesh.normals, 3));
  // a copy: the view order rewrites it
  geometry.setIndex(new THREE.BufferAttribute(Uint32Array.from(mesh.indices), 1));
  return geometry;
}

// io/mesh.py _flatten: every triangle's corners split, each with its face's normal.
export function flatMesh(mesh: MeshData): MeshData {
  const count = mesh.indices.length;
  const positions = new Float32Array(count * 3);
  const normals = new Float32Array(count * 3);
  for (let t = 0; t < count; t += 3) {
    const corner = [0, 1, 2].map((k) => mesh.indices[t + k] * 3);
    const p = corner.map((c) => [mesh.positions[c], mesh.positions[c + 1], mesh.positions[c + 2]]);
    const e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    const e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
      e1[0] * e2[1] - e1[1] * e2[0]];
    const length = Math.hypot(n[0], n[1], n[2]) || 1;
    for (let k = 0; k < 3; k++) {
      for (let a = 0; a < 3; a++) {
        positions[(t + k) * 3 + a] = p[k][a];
        normals[(t + k) * 3 + a] = n[a] / length;
      }
    }
  }
  const indices = new Uint32Array(count).map((_, i) => i);
  return { ...mesh, positions, normals, indices };
}

export const DEPTH_LAYERS = 32;

// Triangles nearest first for one view, in DEPTH_LAYERS slabs of depth, the file's order kept
// within a slab; early depth testing then shades a covered pixel about once. Returns the indices
// in their new order. (The Python renderer, made for meshes of tens of millions of triangles,
// groups them once into cells instead and orders the cells per view: passes/draw_order.py. A
// mesh the page can hold is re-sorted here in a few milliseconds.)
export function frontToBack(positions: Float32Array, indices: Uint32Array, modelView: number[])
    : Uint32Array {
  const count = indices.length / 3;
  const depth = new Float32Array(count);
  const [a, b, c, d] = [modelView[8], modelView[9], modelView[10], modelView[11]];
  let lo = Infinity, hi = -Infinity;
  for (let t = 0; t < count; t++) {
    let z = 0;
    for (let k = 0; k < 3; k++) {
      const i = indices[t * 3 + k] * 3;
      z += a * positions[i] + b * positions[i + 1] + c * positions[i + 2];
    }
    depth[t] = -(z / 3 + d);
    lo = Math.min(lo, depth[t]);
    hi = Math.max(hi, depth[t]);
  }
  const span = hi - lo || 1;
  const layer = new Uint8Array(count);
  const starts = new Uint32Array(DEPTH_LAYERS + 1);
  for (let t = 0; t < count; t++) {
    layer[t] = Math.min(Math.floor(((depth[t] - lo) / span) * DEPTH_LAYERS), DEPTH_LAYERS - 1);
    starts[layer[t] + 1]++;
  }
  for (let l = 0; l < DEPTH_LAYERS; l++) starts[l + 1] += starts[l];
  const out = new Uint32Array(indices.length);
  for (let t = 0; t < count; t++) {
    const at = starts[layer[t]]++ * 3;
    out[at] = indices[t * 3]; out[at + 1] = indices[t * 3 + 1]; out[at + 2] = indices[t * 3 + 2];
  }
  return out;
}

// The index buffer reordered for the view when it has turned by more than a few degrees since
// the last order was made (the order only saves work; any order draws the same picture).
export class ViewOrder {
  private direction: number[] | null = null;

  constructor(private readonly geometry: THREE.BufferGeometry, private readonly positions: Float32Array,
              private readonly indices: Uint32Array) {}

  update(modelView: number[]): void {
    const direction = [modelView[8], modelView[9], modelView[10]];
    if (this.direction) {
      const cos = direction[0] * this.direction[0] + direction[1] * this.direction[1]
        + direction[2] * this.direction[2];
      if (cos > Math.cos((5 * Math.PI) / 180)) return;
    }
    this.direction = direction;
    const index = this.geometry.getIndex()!;
    (index.array as Uint32Array).set(frontToBack(this.positions, this.indices, modelView));
    index.needsUpdate = true;
  }
}

export class SurfacePass {
  static readonly shader = "surface/surface.glsl";
  readonly writesViewDepth = true; // the normal target's alpha holds -z_camera
  private readonly drawable: Drawable;

  // ``sphere``: where the mesh bounds solids seen from outside (MeshData.encloses), its bounding
  // sphere: from an eye outside it the back faces never show and are culled, as the Python
  // surface pass does (passes/surface_pass.py culls_back_faces); from inside, they are drawn
  constructor(geometry: THREE.BufferGeometry, private readonly style: Style,
              private readonly order: ViewOrder | null = null,
              private readonly sphere: { centre: number[]; radius: number } | null = null) {
    const material = makeMaterial(SurfacePass.shader, styleDefines(style),
                                  { depthTest: true, depthWrite: true, side: THREE.DoubleSide });
    this.drawable = new Drawable(geometry, material);
  }

  // passes/surface_pass.py culls_back_faces
  private cullsBackFaces(modelView: number[]): boolean {
    if (!this.sphere) return false;
    const eye = transformPoint(invert(modelView), [0, 0, 0]); // the camera in object space
    const { centre, radius } = this.sphere;
    return Math.hypot(eye[0] - centre[0], eye[1] - centre[1], eye[2] - centre[2]) > radius;
  }

  get material(): THREE.RawShaderMaterial { return this.drawable.material; }

  render(renderer: THREE.WebGLRenderer, target: GBuffer, framing: Framing, noiseScale: number,
         noise: NoiseTextures | null): void {
    target.clear(renderer);
    this.material.side = this.cullsBackFaces(framing.modelView) ? THREE.FrontSide
                                                                 : THREE.DoubleSide;
    this.order?.update(framing.modelView);
    const normalMatrix = transpose3(invert3(upper3(framing.modelView)));
    setUniforms(this.material, {
      u_model_view: mat4(framing.modelView),
      u_projection: mat4(framing.projection),
      u_normal_matrix: mat3(normalMatrix),
      ...lightingUniforms(this.style),
      ...noiseUniforms(this.style, noise, noiseScale),
    });
    this.drawable.render(renderer);
  }

  dispose(): void { this.drawable.dispose(); }
}
