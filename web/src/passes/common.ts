// What every pass shares: matrices as three.js uniforms, the full-screen triangle, and the
// shading uniforms of passes/shading.py (lighting, noise binding).
import * as THREE from "three";
import { invert, multiply, type Framing, type Mat4 } from "../camera";
import type { NoiseTextures } from "../noise";
import type { DotTextures } from "../pointset";
import { schema, type Style } from "../schema";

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

// A render target drawing into ``colour`` (a render target's texture three.js has made) and, where
// given, the depth renderbuffer of ``depthOf``, in a framebuffer of our own: three.js has no
// target that shares another's attachments (moderngl's framebuffers do it freely).
export function sharedTarget(renderer: THREE.WebGLRenderer, colour: THREE.WebGLRenderTarget,
                             depthOf: THREE.WebGLRenderTarget | null = null)
    : { target: THREE.WebGLRenderTarget; framebuffer: WebGLFramebuffer } {
  renderer.setRenderTarget(colour); // makes the textures
  if (depthOf) renderer.setRenderTarget(depthOf);
  const gl = renderer.getContext() as WebGL2RenderingContext;
  const texture = (renderer.properties.get(colour.texture) as any).__webglTexture as WebGLTexture;
  const framebuffer = gl.createFramebuffer()!;
  renderer.state.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
  if (depthOf) {
    const depth = (renderer.properties.get(depthOf) as any).__webglDepthbuffer as WebGLRenderbuffer;
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
  }
  renderer.state.bindFramebuffer(gl.FRAMEBUFFER, null);
  renderer.setRenderTarget(null);
  const target = new THREE.WebGLRenderTarget(colour.width, colour.height, { depthBuffer: false });
  (renderer as any).setRenderTargetFramebuffer(target, framebuffer);
  return { target, framebuffer };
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

// passes/shading.py bind_noise (round dots read no noise: null)
export function noiseUniforms(style: Style, noise: NoiseTextures | null, noiseScale: number)
    : Record<string, unknown> {
  if (!noise) return {};
  const res = style.noise_res as number;
  return {
    t_noise: noise.noise, u_noise_scale: noiseScale, u_noise_seed: style.seed,
    u_noise_res: res, u_aa_radius: (style.aa_radius as number) / res,
    t_noise_cdf: noise.cdf, u_noise_cdf_size: noise.cdfSize,
  };
}

// passes/shading.py pixel_world: object units one pixel spans at view depth z, as (x, y) in
// x + y z (the camera is rigid, so camera units are object units)
export function pixelWorld(projection: Mat4, height: number): [number, number] {
  const span = 2 / (projection[5] * height);
  return projection[14] !== 0 ? [0, span] : [span, 0];
}

// passes/shading.py screen_texel_uniforms: texel dots of one size on the page (NOISE_SCREEN)
export function screenTexelUniforms(framing: Framing, size: [number, number], texelPixels: number)
    : Record<string, unknown> {
  const m = framing.modelView;
  return {
    u_noise_depth: new THREE.Vector4(-m[8], -m[9], -m[10], -m[11]),
    u_noise_pixel_world: new THREE.Vector2(...pixelWorld(framing.projection, size[1])),
    u_texel_pixels: texelPixels,
  };
}

// passes/shading.py DotScale: the dots' diameter in G-buffer pixels and the object units of the
// point set's finest cells
export interface DotScale { pixels: number; cell: number }

// passes/shading.py bind_dots: what the round-dot search (lib/dots.glsl) reads for one view on
// a ``size`` target; ``capacity``: the dots per pixel the dot passes hold (the object units a
// pixel spans come with the dot passes' own uniforms, dots.ts pixelValues)
export function dotUniforms(framing: Framing, size: [number, number], scale: DotScale,
                            capacity: number, textures: DotTextures): Record<string, unknown> {
  const inverse = invert(framing.modelView);
  let eye: THREE.Vector4;
  if (framing.projection[14] !== 0) {
    eye = new THREE.Vector4(inverse[3], inverse[7], inverse[11], 1);
  } else { // the rotation's image of (0, 0, -1): minus its third column
    const forward = [-inverse[2], -inverse[6], -inverse[10]];
    const length = Math.hypot(forward[0], forward[1], forward[2]);
    eye = new THREE.Vector4(forward[0] / length, forward[1] / length, forward[2] / length, 0);
  }
  // points given along the point set's axes: R^T takes them to object space
  const r = schema.constants.LATTICE_ROTATION;
  const latticeToObject: Mat4 = [r[0], r[3], r[6], 0, r[1], r[4], r[7], 0,
                                 r[2], r[5], r[8], 0, 0, 0, 0, 1];
  return {
    t_points: textures.points, t_dot_density: textures.density,
    // clip space of points given along the point set's axes: P MV R^T
    u_lattice_to_clip: mat4(multiply(multiply(framing.projection, framing.modelView),
                                     latticeToObject)),
    u_screen_size: new THREE.Vector2(size[0], size[1]),
    u_eye: eye,
    u_lattice: mat3(r),
    u_dot_diameter: scale.pixels,
    u_dot_capacity: capacity,
    u_cell: scale.cell,
  };
}
