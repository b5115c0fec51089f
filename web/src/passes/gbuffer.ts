// passes/gbuffer.py: colour (RGBA8: paper brightness and coverage) and camera-space normal
// (RGBA16F, the view depth in alpha, 0 on paper, negated where no outline may start; RGBA32F
// with ``preciseDepth``, for the round-dot search), written by one draw into two targets.
import * as THREE from "three";
import { sharedTarget } from "./common";

export class GBuffer {
  readonly target: THREE.WebGLRenderTarget;
  private colourTarget: THREE.WebGLRenderTarget | null = null;
  private colourFramebuffer: WebGLFramebuffer | null = null;

  constructor(readonly size: [number, number], options: { normals?: boolean;
              linearColour?: boolean; preciseDepth?: boolean } = {}) {
    const normals = options.normals ?? true;
    this.target = new THREE.WebGLRenderTarget(size[0], size[1], {
      count: normals ? 2 : 1, depthBuffer: true, stencilBuffer: false,
      type: THREE.UnsignedByteType, format: THREE.RGBAFormat, generateMipmaps: false,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
    });
    const colour = this.target.textures[0];
    // ssaa's resolve reads the larger colour with bilinear taps (post/downsample.glsl)
    if (options.linearColour) colour.minFilter = colour.magFilter = THREE.LinearFilter;
    colour.colorSpace = THREE.NoColorSpace;
    if (normals) {
      const normal = this.target.textures[1];
      normal.type = options.preciseDepth ? THREE.FloatType : THREE.HalfFloatType;
      normal.colorSpace = THREE.NoColorSpace;
    }
  }

  get colour(): THREE.Texture { return this.target.textures[0]; }
  get normal(): THREE.Texture { return this.target.textures[1]; }

  // white paper with no coverage; a normal's alpha of 0 marks paper for the edge pass
  clear(renderer: THREE.WebGLRenderer): void {
    renderer.setRenderTarget(this.target);
    renderer.setClearColor(0xffffff, 0);
    renderer.clear(true, true, false);
  }

  // The colour texture alone as a target, for the silhouette pass, which reads the normal and
  // must not have it attached (passes/silhouette_pass.py framebuffer_for).
  colourOnly(renderer: THREE.WebGLRenderer): THREE.WebGLRenderTarget {
    if (this.colourTarget) return this.colourTarget;
    // the colour texture of the MRT target, in a framebuffer alone
    const made = sharedTarget(renderer, this.target);
    this.colourTarget = made.target;
    this.colourFramebuffer = made.framebuffer;
    return made.target;
  }

  dispose(renderer: THREE.WebGLRenderer): void {
    if (this.colourFramebuffer) {
      (renderer.getContext() as WebGL2RenderingContext).deleteFramebuffer(this.colourFramebuffer);
    }
    this.target.dispose();
  }
}
