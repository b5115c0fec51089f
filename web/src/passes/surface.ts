// passes/surface_pass.py: one draw of the mesh lights it, samples the solid noise at the
// object position and makes the stipple test (shaders/surface/surface.glsl), into the G-buffer.
import * as THREE from "three";
import { invert3, transpose3, upper3, type Framing } from "../camera";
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
  geometry.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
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

export class SurfacePass {
  static readonly shader = "surface/surface.glsl";
  readonly writesViewDepth = true; // the normal target's alpha holds -z_camera
  private readonly drawable: Drawable;

  constructor(geometry: THREE.BufferGeometry, private readonly style: Style) {
    const material = makeMaterial(SurfacePass.shader, styleDefines(style),
                                  { depthTest: true, depthWrite: true, side: THREE.DoubleSide });
    this.drawable = new Drawable(geometry, material);
  }

  get material(): THREE.RawShaderMaterial { return this.drawable.material; }

  render(renderer: THREE.WebGLRenderer, target: GBuffer, framing: Framing, noiseScale: number,
         noise: NoiseTextures): void {
    target.clear(renderer);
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
