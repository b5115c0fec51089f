// passes/resolve_pass.py SupersampleResolve (--aa ssaa:K): the K-times larger colour,
// box-filtered down to the output size (post/downsample.glsl). MSAA's resolve needs
// sampler2DMS, which GLSL ES 3.00 lacks: the viewer offers ssaa instead.
import * as THREE from "three";
import { makeMaterial, setUniforms } from "../shaders";
import { Drawable, fullscreenTriangle } from "./common";

export class SupersampleResolve {
  static readonly shader = "post/downsample.glsl";
  readonly output: THREE.WebGLRenderTarget;
  private readonly drawable: Drawable;

  // ``offset``: source pixels beyond each edge of the picture it holds (the round dots' guard)
  constructor(factor: number, size: [number, number], private readonly transparent: boolean,
              private readonly offset = 0) {
    this.drawable = new Drawable(fullscreenTriangle(),
                                 makeMaterial(SupersampleResolve.shader, { SSAA_FACTOR: factor }));
    this.output = new THREE.WebGLRenderTarget(size[0], size[1], {
      depthBuffer: false, type: THREE.UnsignedByteType, generateMipmaps: false,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
    });
    this.output.texture.colorSpace = THREE.NoColorSpace;
  }

  render(renderer: THREE.WebGLRenderer, source: THREE.Texture,
         box: [number, number, number, number] | null): void {
    renderer.setRenderTarget(this.output);
    this.output.scissorTest = false;
    if (box) { // paper outside, the filtered picture inside
      renderer.setClearColor(0xffffff, 0);
      renderer.clear(true, false, false);
      this.output.scissor.set(...box);
      this.output.scissorTest = true;
      renderer.setRenderTarget(this.output);
    }
    setUniforms(this.drawable.material, { t_colour: source,
                                          u_straight_alpha: this.transparent,
                                          u_source_offset: this.offset });
    this.drawable.render(renderer);
    this.output.scissorTest = false;
  }

  dispose(): void {
    this.drawable.dispose();
    this.output.dispose();
  }
}
