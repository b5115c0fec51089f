// What every pass shares: matrices as three.js uniforms, the full-screen triangle, and the
// shading uniforms of passes/shading.py (lighting, noise binding).
import * as THREE from "three";
import type { Mat4 } from "../camera";
import type { NoiseTextures } from "../noise";
import type { Style } from "../schema";

export const mat4 = (m: Mat4) => new THREE.Matrix4().set(...(m as [
  number, number, number, number, number, number, number, number,
  number, number, number, number, number, number, number, number]));
export const mat3 = (m: number[]) => new THREE.Matrix3().set(...(m as [
  number, number, number, number, number, number, number, number, number]));

// One scene holding one drawable, drawn by a camera three.js needs but the shaders ignore
// (RawShaderMaterial: every matrix is a uniform of our own).
export class Drawable {
  readonly scene = new THREE.Scene();
  readonly mesh: THREE.Mesh;
  private static camera = new THREE.Camera();

  constructor(geometry: THREE.BufferGeometry, material: THREE.Material) {
    this.mesh = new THREE.Mesh(geometry, material);
    this.mesh.frustumCulled = false;
    this.mesh.matrixAutoUpdate = false;
    this.scene.add(this.mesh);
    this.scene.matrixWorldAutoUpdate = false;
  }

  get material(): THREE.RawShaderMaterial {
    return this.mesh.material as THREE.RawShaderMaterial;
  }

  render(renderer: THREE.WebGLRenderer): void {
    renderer.render(this.scene, Drawable.camera);
  }

  dispose(): void {
    this.material.dispose();
  }
}

// passes/fullscreen.py: the triangle lib/fullscreen.glsl makes from gl_VertexID; the position
// attribute is never read, it only tells three.js to draw three vertices.
let triangle: THREE.BufferGeometry | null = null;
export function fullscreenTriangle(): THREE.BufferGeometry {
  if (!triangle) {
    triangle = new THREE.BufferGeometry();
    triangle.setAttribute("position", new THREE.BufferAttribute(new Float32Array(9), 3));
  }
  return triangle;
}

// passes/shading.py lighting_uniforms
export function lightingUniforms(style: Style): Record<string, unknown> {
  const light = style.light as number[];
  const length = Math.hypot(light[0], light[1], light[2]);
  const direction = length > 0 ? light.map((v) => v / length) : [0, 0, 1];
  return {
    u_light_dir: new THREE.Vector3(direction[0], direction[1], direction[2]),
    u_ambient: style.ambient, u_diffuse: style.diffuse, u_gamma: style.gamma,
  };
}

// passes/shading.py bind_noise
export function noiseUniforms(style: Style, noise: NoiseTextures, noiseScale: number)
    : Record<string, unknown> {
  const res = style.noise_res as number;
  return {
    t_noise: noise.noise, u_noise_scale: noiseScale,
    u_noise_res: res, u_aa_radius: (style.aa_radius as number) / res,
    t_noise_cdf: noise.cdf, u_noise_cdf_size: noise.cdfSize,
  };
}
