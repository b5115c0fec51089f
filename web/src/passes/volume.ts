// passes/volume_pass.py: one draw of the proxy box's back faces ray-casts every covered pixel
// (shaders/volume/raycast.glsl) and writes the same G-buffer as the surface pass.
import * as THREE from "three";
import { invert, invert3, multiply, multiply3, transpose3, upper3, type Framing } from "../camera";
import type { NoiseTextures } from "../noise";
import { styleDefines, type Style } from "../schema";
import { makeMaterial, setUniforms } from "../shaders";
import { BRICK_SIZE, MAX_RANGES, type VolumeField } from "../volume";
import { Drawable, lightingUniforms, mat3, mat4, noiseUniforms } from "./common";
import type { GBuffer } from "./gbuffer";

const CUBE_CORNERS = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0,
  0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1]);
const CUBE_TRIANGLES = new Uint32Array([0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
  2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5]);

function texture3d(data: Uint16Array | Uint8Array, dims: number[], linear: boolean) {
  const texture = new THREE.Data3DTexture(data, dims[0], dims[1], dims[2]);
  texture.format = THREE.RedFormat;
  if (data instanceof Uint16Array) {
    texture.type = THREE.UnsignedShortType;
    texture.internalFormat = null;
    // R16 (EXT_texture_norm16): read as value / 65535, as moderngl's "nu2"
    (texture as any).normalized = true;
  } else {
    texture.type = THREE.UnsignedByteType;
  }
  texture.minFilter = texture.magFilter = linear ? THREE.LinearFilter : THREE.NearestFilter;
  texture.wrapS = texture.wrapT = texture.wrapR = THREE.ClampToEdgeWrapping;
  texture.unpackAlignment = 1;
  texture.needsUpdate = true;
  return texture;
}

export interface VolumePassOptions {
  occupancy: Uint8Array;
  box: [number[], number[]];
  mode: string;
  composite: boolean;
  smoothed: Uint16Array | null;
  ranges: [number, number, number][] | null;
  ramp: [number, number];
  opacity: number;
  step: number;
}

export class VolumePass {
  static readonly shader = "volume/raycast.glsl";
  readonly writesViewDepth = true;
  private readonly drawable: Drawable;
  private readonly textures: THREE.Texture[] = [];
  private readonly objectToTex: number[];
  private readonly staticUniforms: Record<string, unknown>;

  constructor(readonly field: VolumeField, private readonly style: Style, options: VolumePassOptions) {
    const mode = options.mode;
    const defines = {
      ...styleDefines(style),
      ISO_MODE: mode === "iso", DVR_MODE: mode === "dvr",
      DVR_RAMP: mode === "dvr" && options.ranges === null,
      COMPOSITE: mode === "dvr" && options.composite,
      SMOOTH_NORMALS: options.smoothed !== null,
      MAX_RANGES,
    };
    const texToObject = field.data.texToObject;
    // the back faces are drawn (a mirroring placement turns the box's winding around)
    const det = (m: number[]) => m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6])
      + m[2] * (m[3] * m[7] - m[4] * m[6]);
    const side = det(upper3(texToObject)) > 0 ? THREE.BackSide : THREE.FrontSide;
    const material = makeMaterial(VolumePass.shader, defines, { depthTest: true, depthWrite: true, side });
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("a_position", new THREE.BufferAttribute(CUBE_CORNERS, 3));
    geometry.setIndex(new THREE.BufferAttribute(CUBE_TRIANGLES, 1));
    this.drawable = new Drawable(geometry, material);

    const dims = field.dims;
    const volume = texture3d(field.data.texels, dims, true);
    const smoothed = options.smoothed ? texture3d(options.smoothed, dims, true) : null;
    const bricks = texture3d(options.occupancy, field.brickCount, false);
    this.textures.push(volume, bricks, ...(smoothed ? [smoothed] : []));

    const packed: THREE.Vector3[] = [];
    const ranges = options.ranges ?? [];
    for (let i = 0; i < MAX_RANGES; i++) {
      const r = ranges[i];
      packed.push(r ? new THREE.Vector3(Math.max(r[0], -1e30), Math.min(r[1], 1e30), r[2])
                    : new THREE.Vector3());
    }
    const spacing = field.data.spacing;
    const minSpacing = Math.min(...spacing);
    const diagonal = Math.hypot(...dims);
    this.objectToTex = invert(texToObject);
    this.staticUniforms = {
      u_tex_to_object: mat4(texToObject),
      u_object_to_tex: mat4(this.objectToTex),
      u_box_min: new THREE.Vector3(...options.box[0]),
      u_box_max: new THREE.Vector3(...options.box[1]),
      u_dims: new THREE.Vector3(...dims),
      u_voxel_length: new THREE.Vector3(...dims.map((n, a) => (n * spacing[a]) / minSpacing)),
      u_brick_size: BRICK_SIZE,
      u_brick_count: field.brickCount.slice(),
      u_step: options.step,
      u_max_steps: Math.ceil(diagonal / options.step) + 4,
      u_ranges: packed,
      u_range_count: Math.min(ranges.length, MAX_RANGES),
      u_ramp: new THREE.Vector2(...options.ramp),
      u_opacity: options.opacity,
      t_volume: volume, t_bricks: bricks, t_smoothed: smoothed ?? volume,
    };
  }

  get material(): THREE.RawShaderMaterial { return this.drawable.material; }

  render(renderer: THREE.WebGLRenderer, target: GBuffer, framing: Framing, noiseScale: number,
         noise: NoiseTextures | null): void {
    target.clear(renderer);
    const modelView = framing.modelView;
    const mvp = multiply(framing.projection, modelView);
    const normalMatrix = transpose3(invert3(upper3(modelView)));
    const covector = multiply3(normalMatrix, transpose3(upper3(this.objectToTex)));
    const [width, height] = target.size;
    setUniforms(this.material, {
      ...this.staticUniforms,
      u_mvp: mat4(mvp),
      u_inv_mvp: mat4(invert(mvp)),
      u_model_view: mat4(modelView),
      u_covector_to_camera: mat3(covector),
      u_viewport: new THREE.Vector4(0, 0, width, height),
      ...lightingUniforms(this.style),
      ...noiseUniforms(this.style, noise, noiseScale),
    });
    this.drawable.render(renderer);
  }

  dispose(): void {
    this.drawable.dispose();
    this.drawable.mesh.geometry.dispose();
    for (const texture of this.textures) texture.dispose();
  }
}
