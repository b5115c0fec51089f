// render.py Renderer: a scene pass fills the G-buffer, the post passes finish the picture
// (silhouettes, then the ssaa resolve), each only where the style asks for it. A Pipeline is
// made for one style and one output size; every frame gives it the view.
import * as THREE from "three";
import { boxCorners, multiply, transformPoint, transpose3, upper3, type Framing } from "./camera";
import type { NoiseTextures } from "./noise";
import { GBuffer } from "./passes/gbuffer";
import { SilhouettePass } from "./passes/silhouette";
import { SupersampleResolve } from "./passes/resolve";
import { mat3 } from "./passes/common";
import { lengthToPixels, type Style } from "./schema";
import { setUniforms } from "./shaders";

export interface ScenePass {
  readonly material: THREE.RawShaderMaterial;
  render(renderer: THREE.WebGLRenderer, target: GBuffer, framing: Framing, noiseScale: number,
         noise: NoiseTextures): void;
  dispose(): void;
}

export type Box = [number, number, number, number];

export class UnsupportedInViewer extends Error {}

// "ssaa:3" -> ["ssaa", 3]; modes without a count give 1 (style.py aa_mode)
export function aaMode(aa: string): [string, number] {
  const [mode, count] = aa.split(":");
  return [mode, count ? Number(count) : 1];
}

// render.py noise_scale_for: texture periods per object unit
export function noiseScaleFor(style: Style, pixelsPerUnit: number, dpi: number | null): number {
  const texelsPerUnit = style.noise_scale !== null
    ? (style.noise_scale as number)
    : pixelsPerUnit / lengthToPixels(style.dot_size, dpi, "--dot-size");
  return texelsPerUnit / (style.noise_res as number);
}

export class Pipeline {
  readonly scale: number;
  readonly renderSize: [number, number];
  readonly gbuffer: GBuffer;
  readonly silhouette: SilhouettePass | null = null;
  readonly ssaa: SupersampleResolve | null = null;
  readonly linePixels: number;

  // how many times larger than the output the G-buffer is (ssaa:K)
  static supersampling(style: Style): number {
    const [kind, count] = aaMode(style.aa as string);
    return kind === "ssaa" ? count : 1;
  }

  constructor(readonly scenePass: ScenePass, readonly style: Style, readonly size: [number, number],
              readonly dpi: number | null, private readonly bounds: [number[], number[]]) {
    const [kind, count] = aaMode(style.aa as string);
    if (kind === "msaa") {
      throw new UnsupportedInViewer("--aa msaa needs multisample textures in the shader "
        + "(sampler2DMS), which WebGL2 does not have: use ssaa:K for the same look");
    }
    this.scale = kind === "ssaa" ? count : 1;
    this.renderSize = [size[0] * this.scale, size[1] * this.scale];
    this.linePixels = style.silhouettes ? lengthToPixels(style.line_width, dpi, "--line-width") : 0;
    this.gbuffer = new GBuffer(this.renderSize, { linearColour: this.scale > 1 });
    if (style.silhouettes) {
      this.silhouette = new SilhouettePass(style, this.renderSize, this.linePixels * this.scale);
    }
    if (this.scale > 1) this.ssaa = new SupersampleResolve(this.scale, size, style.transparent as boolean);
  }

  // render.py screen_box: the G-buffer pixels the object can cover, grown by ``margin``
  // (with ``scale``, the output pixels holding them); null where the box reaches behind the eye
  screenBox(framing: Framing, margin = 0, scale = 1): Box | null {
    const mvp = multiply(framing.projection, framing.modelView);
    const clip = boxCorners(this.bounds[0], this.bounds[1]).map((c) => transformPoint(mvp, c));
    if (clip.some((c) => c[3] <= 1e-9)) return null;
    const [w, h] = this.renderSize;
    const xs = clip.map((c) => (c[0] / c[3] * 0.5 + 0.5) * w);
    const ys = clip.map((c) => (c[1] / c[3] * 0.5 + 0.5) * h);
    const x0 = Math.floor(Math.max(Math.min(...xs) - margin, 0) / scale);
    const y0 = Math.floor(Math.max(Math.min(...ys) - margin, 0) / scale);
    const x1 = Math.ceil(Math.min(Math.max(...xs) + margin, w) / scale);
    const y1 = Math.ceil(Math.min(Math.max(...ys) + margin, h) / scale);
    if (x1 <= x0 || y1 <= y0) return [0, 0, 0, 0];
    return [x0, y0, x1 - x0, y1 - y0];
  }

  // The frame as (pass name, run it), in order, as render.py Renderer.passes.
  passes(renderer: THREE.WebGLRenderer, framing: Framing, noise: NoiseTextures)
      : [string, () => void][] {
    const noiseScale = noiseScaleFor(this.style, framing.pixelsPerUnit, this.dpi);
    const stages: [string, () => void][] = [["scene", () => {
      // tangent-plane anti-aliasing builds its disc in object space (lib/stipple.glsl)
      setUniforms(this.scenePass.material,
                  { u_view_to_object: mat3(transpose3(upper3(framing.modelView))) });
      this.scenePass.render(renderer, this.gbuffer, framing, noiseScale, noise);
    }]];
    const silhouette = this.silhouette;
    if (silhouette) {
      const box = this.screenBox(framing, silhouette.reach[0] + silhouette.reach[1] + 1);
      stages.push(["silhouettes", () => silhouette.render(renderer, this.gbuffer, framing, box)]);
    }
    const ssaa = this.ssaa;
    if (ssaa) {
      const lineMargin = silhouette ? silhouette.reach[0] + silhouette.reach[1] : 0;
      const box = this.screenBox(framing, lineMargin + this.scale, this.scale);
      stages.push(["ssaa_resolve", () => ssaa.render(renderer, this.gbuffer.colour, box)]);
    }
    return stages;
  }

  draw(renderer: THREE.WebGLRenderer, framing: Framing, noise: NoiseTextures): void {
    for (const [, run] of this.passes(renderer, framing, noise)) run();
    renderer.setRenderTarget(null);
  }

  // the RGBA8 target holding the finished picture (paper brightness, coverage)
  get output(): THREE.WebGLRenderTarget {
    return this.ssaa ? this.ssaa.output : this.gbuffer.target;
  }

  // The picture as rows top to bottom: grey (or grey and alpha), as render.py read() gives it.
  read(renderer: THREE.WebGLRenderer): { width: number; height: number; rgba: Uint8Array } {
    const [width, height] = this.size;
    const raw = new Uint8Array(width * height * 4);
    renderer.readRenderTargetPixels(this.output, 0, 0, width, height, raw, undefined, 0);
    const rgba = new Uint8Array(raw.length);
    for (let y = 0; y < height; y++) {
      rgba.set(raw.subarray((height - 1 - y) * width * 4, (height - y) * width * 4), y * width * 4);
    }
    return { width, height, rgba };
  }

  // Copy the picture to the canvas (the default framebuffer), pixel for pixel.
  present(renderer: THREE.WebGLRenderer): void {
    const gl = renderer.getContext() as WebGL2RenderingContext;
    renderer.setRenderTarget(this.output);
    const framebuffer = (renderer.properties.get(this.output) as any).__webglFramebuffer as WebGLFramebuffer;
    const [width, height] = this.size;
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, framebuffer);
    gl.readBuffer(gl.COLOR_ATTACHMENT0);
    gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
    gl.blitFramebuffer(0, 0, width, height, 0, 0, width, height, gl.COLOR_BUFFER_BIT, gl.NEAREST);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    renderer.resetState();
  }

  dispose(renderer: THREE.WebGLRenderer): void {
    this.silhouette?.dispose();
    this.ssaa?.dispose();
    this.gbuffer.dispose(renderer);
  }
}
