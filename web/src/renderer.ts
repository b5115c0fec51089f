// render.py Renderer: a scene pass fills the G-buffer, the post passes finish the picture
// (round dots, silhouettes, then the ssaa resolve), each only where the style asks for it. A
// Pipeline is made for one style and one output size; every frame gives it the view.
import * as THREE from "three";
import { boxCorners, multiply, transformPoint, transpose3, upper3, type Framing } from "./camera";
import type { NoiseTextures } from "./noise";
import type { DotTextures } from "./pointset";
import { DotPasses, tileCapacity, tileSize } from "./passes/dots";
import { GBuffer } from "./passes/gbuffer";
import { SilhouettePass } from "./passes/silhouette";
import { SupersampleResolve } from "./passes/resolve";
import { dotUniforms, mat3, pixelWorld, screenTexelUniforms } from "./passes/common";
import { lengthToPixels, schema, styleDefines, StyleError, type Style } from "./schema";
import { setUniforms } from "./shaders";

export interface ScenePass {
  readonly material: THREE.RawShaderMaterial;
  render(renderer: THREE.WebGLRenderer, target: GBuffer, framing: Framing, noiseScale: number,
         noise: NoiseTextures | null): void;
  dispose(): void;
}

// What one frame is drawn from beside the pipeline's own passes.
export interface FrameInputs {
  framing: Framing;
  // the default framing (zoom 1, no pan) of the same camera: round dots' cell scale
  reference: Framing;
  centre: number[];           // of the bounding sphere, object space
  radius: number;             // of the bounding sphere
  zoom: number;
  noise: NoiseTextures | null; // texel dots
  dots: DotTextures | null;    // round dots: the point set and the calibration for the frame's
                               // dot size (Pipeline.roundDotPixels)
}

export type Box = [number, number, number, number];

export class UnsupportedInViewer extends Error {}

// passes/shading.py round_dots: whether the dot passes draw round dots from the G-buffer
// (read off the switches Python gives the style, so the rule is Python's alone)
export function roundDots(style: Style): boolean {
  return styleDefines(style).DOTS_ROUND === true;
}

// render.py check_round_dot_modes, dot_pixels_for and the refusals of Renderer.__init__: the
// style checks a Renderer makes before drawing, with the same messages.
export function checkDotModes(style: Style, dpi: number | null): void {
  const [aa] = aaMode(style.aa as string);
  if (roundDots(style)) {
    if (aa === "msaa" || aa === "tangent") {
      throw new StyleError(`--aa ${style.aa} cannot anti-alias round dots: use --aa analytic `
        + "(smooth disc edges) or ssaa:K, or --dots texel");
    }
    if (style.noise_scale !== null) {
      throw new StyleError("--noise-scale sets texel dots: give --dot-size for round dots, or "
        + "--dots texel");
    }
    dotPixelsFor(style, dpi);
  }
  if (screenTexels(style) && (aa === "tangent" || aa === "analytic")) {
    throw new StyleError(`--aa ${style.aa} filters texel dots at one scale: give `
      + "--dot-scaling object with it, or use --dots round");
  }
}

// render.py dot_pixels_for: --dot-size in output pixels, refused outside 1 to 64 pixels
export function dotPixelsFor(style: Style, dpi: number | null): number {
  const pixels = lengthToPixels(style.dot_size, dpi, "--dot-size");
  const [lo, hi] = schema.constants.DOT_PIXELS_RANGE;
  if (!(pixels >= lo && pixels <= hi)) {
    throw new StyleError(`--dot-size must be ${lo} to ${hi} pixels, got ${Number(pixels.toPrecision(6))} pixels`);
  }
  return pixels;
}

// texel dots of one size on the page (--dots texel --dot-scaling screen): Renderer.screen_texels
export function screenTexels(style: Style): boolean {
  return styleDefines(style).NOISE_SCREEN === true;
}

// render.py dot_cell: the object units of the point set's finest cells for the default
// framing and dots ``dotPixels`` wide (output pixels times the supersampling): the power of two
// (over the set's cells per period) at or below the finest spacing the search draws
// (FINEST_CELL_PIXELS, or DENSEST_SPACING of a diameter for large dots) at the nearest depth the
// bounding sphere reaches there (from its centre's depth, whichever way the view turns), over
// ZOOM_IN_ROOM (closer views blend in finer copies of the set: shaders/lib/dots.glsl)
export function dotCell(reference: Framing, centre: number[], radius: number, height: number,
                        dotPixels: number): number {
  const { DOT_CELLS, ZOOM_IN_ROOM } = schema.constants;
  const world = nearestPixelWorld(reference, centre, radius, height) * densestSpacing(dotPixels);
  return 2 ** Math.floor(Math.log2(world / ZOOM_IN_ROOM * DOT_CELLS)) / DOT_CELLS;
}

// render.py densest_spacing: the finest spacing the round-dot search draws, in pixels
function densestSpacing(dotPixels: number): number {
  const { FINEST_CELL_PIXELS, DENSEST_SPACING } = schema.constants;
  return Math.max(FINEST_CELL_PIXELS, DENSEST_SPACING * dotPixels);
}

// render.py nearest_pixel_world: the object units a pixel spans at the nearest depth the
// bounding sphere reaches (from its centre's depth, so whichever way the view turns)
function nearestPixelWorld(framing: Framing, centre: number[], radius: number,
                           height: number): number {
  const [base, perDepth] = pixelWorld(framing.projection, height);
  const depth = -transformPoint(framing.modelView, centre)[2];
  return base + perDepth * Math.max(depth - radius, framing.near);
}

// render.py close_up: whether a pixel of ``framing`` may be close enough for the search to
// blend in finer copies of the point set (its close-up variant, DOT_FINER_COPIES)
export function closeUp(framing: Framing, centre: number[], radius: number, height: number,
                        dotPixels: number, cell: number): boolean {
  const world = nearestPixelWorld(framing, centre, radius, height);
  return cell > schema.constants.FINER_COPIES_FROM * densestSpacing(dotPixels) * world;
}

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

// render.py guard_pixels: round dots' G-buffer pixels beyond each edge of the picture, cropped
// when it is read: three tiles, rounded up to whole tiles and whole 2x2 quads
export function guardPixels(dotPixels: number, analytic: boolean): number {
  const tile = tileSize(dotPixels, analytic);
  const step = tile % 2 === 0 ? tile : 2 * tile;
  return Math.ceil((3 * tile) / step) * step;
}

// render.py guarded: ``framing`` of a picture of ``size`` widened by ``guard`` pixels each side
export function guarded(framing: Framing, size: [number, number], guard: number): Framing {
  if (guard === 0) return framing;
  const sx = size[0] / (size[0] + 2 * guard);
  const sy = size[1] / (size[1] + 2 * guard);
  const widen = [sx, 0, 0, 0, 0, sy, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  return { ...framing, projection: multiply(widen, framing.projection) };
}

export class Pipeline {
  readonly scale: number;
  // the picture in G-buffer pixels; renderSize adds the round dots' guard band around it
  readonly pictureSize: [number, number];
  readonly guard: number;
  readonly renderSize: [number, number];
  readonly gbuffer: GBuffer;
  readonly silhouette: SilhouettePass | null = null;
  readonly ssaa: SupersampleResolve | null = null;
  readonly linePixels: number;
  readonly roundDots: boolean;
  // round dots: made for one dot size (object-scaled dots change it with the zoom)
  private dots: DotPasses | null = null;

  // how many times larger than the output the G-buffer is (ssaa:K)
  static supersampling(style: Style): number {
    const [kind, count] = aaMode(style.aa as string);
    return kind === "ssaa" ? count : 1;
  }

  // render.py Renderer._round_dot_pixels: the round dots' diameter in G-buffer pixels,
  // --dot-size, or with --dot-scaling object the size it has at the default framing times the zoom
  static roundDotPixels(style: Style, dpi: number | null, zoom: number): number {
    let output = dotPixelsFor(style, dpi);
    const scale = Pipeline.supersampling(style);
    if (style.dot_scaling === "object") {
      output *= zoom;
      if (!(output * scale >= 1)) {
        throw new StyleError(`--dot-scaling object at --zoom ${Number(zoom.toPrecision(6))} makes the `
          + "dots smaller than a pixel");
      }
    }
    return output * scale;
  }

  constructor(readonly scenePass: ScenePass, readonly style: Style, readonly size: [number, number],
              readonly dpi: number | null, private readonly bounds: [number[], number[]]) {
    const [kind, count] = aaMode(style.aa as string);
    if (kind === "msaa") {
      throw new UnsupportedInViewer("--aa msaa needs multisample textures in the shader "
        + "(sampler2DMS), which WebGL2 does not have: use ssaa:K for the same look");
    }
    checkDotModes(style, dpi);
    this.scale = kind === "ssaa" ? count : 1;
    this.pictureSize = [size[0] * this.scale, size[1] * this.scale];
    this.roundDots = roundDots(style);
    // the guard of the dots at the default framing, whatever the zoom (render.py Renderer)
    this.guard = this.roundDots
      ? guardPixels(dotPixelsFor(style, dpi) * this.scale, kind === "analytic") : 0;
    this.renderSize = [this.pictureSize[0] + 2 * this.guard, this.pictureSize[1] + 2 * this.guard];
    this.linePixels = style.silhouettes ? lengthToPixels(style.line_width, dpi, "--line-width") : 0;
    this.gbuffer = new GBuffer(this.renderSize, { linearColour: this.scale > 1,
                                                  preciseDepth: this.roundDots });
    if (style.silhouettes) {
      this.silhouette = new SilhouettePass(style, this.renderSize, this.linePixels * this.scale);
    }
    if (this.scale > 1) {
      this.ssaa = new SupersampleResolve(this.scale, size, style.transparent as boolean, this.guard);
    }
  }

  // render.py screen_box: the G-buffer pixels the object can cover (``framing``: the G-buffer's),
  // grown by ``margin`` (with ``scale``, the output pixels holding them, the guard band left
  // out); null where the box reaches behind the eye
  screenBox(framing: Framing, margin = 0, scale = 1): Box | null {
    const mvp = multiply(framing.projection, framing.modelView);
    const clip = boxCorners(this.bounds[0], this.bounds[1]).map((c) => transformPoint(mvp, c));
    if (clip.some((c) => c[3] <= 1e-9)) return null;
    let [w, h] = this.renderSize;
    let xs = clip.map((c) => (c[0] / c[3] * 0.5 + 0.5) * w);
    let ys = clip.map((c) => (c[1] / c[3] * 0.5 + 0.5) * h);
    if (scale > 1) {
      xs = xs.map((x) => (x - this.guard) / scale);
      ys = ys.map((y) => (y - this.guard) / scale);
      margin /= scale;
      [w, h] = this.size;
    }
    const x0 = Math.floor(Math.max(Math.min(...xs) - margin, 0));
    const y0 = Math.floor(Math.max(Math.min(...ys) - margin, 0));
    const x1 = Math.ceil(Math.min(Math.max(...xs) + margin, w));
    const y1 = Math.ceil(Math.min(Math.max(...ys) + margin, h));
    if (x1 <= x0 || y1 <= y0) return [0, 0, 0, 0];
    return [x0, y0, x1 - x0, y1 - y0];
  }

  // The dot passes for dots of ``dotPixels`` (G-buffer pixels), made again when that changes.
  private dotPasses(dotPixels: number, renderer: THREE.WebGLRenderer): DotPasses {
    if (this.dots && this.dots.dotPixels !== dotPixels) {
      this.dots.dispose(renderer);
      this.dots = null;
    }
    this.dots ??= new DotPasses(this.renderSize, dotPixels, {
      analytic: aaMode(this.style.aa as string)[0] === "analytic",
      threeTone: this.style.tone === "three-tone",
      thinned: this.style.noise === "blue",
      linearPicture: this.scale > 1,
      searchDefines: styleDefines(this.style),
    });
    return this.dots;
  }

  // The frame as (pass name, run it), in order, as render.py Renderer.passes.
  passes(renderer: THREE.WebGLRenderer, inputs: FrameInputs): [string, () => void][] {
    const { noise } = inputs;
    // the output picture's framing widened over the guard band: every pass draws the G-buffer's
    const framing = guarded(inputs.framing, this.pictureSize, this.guard);
    const noiseScale = noiseScaleFor(this.style, framing.pixelsPerUnit, this.dpi);
    let dots: DotPasses | null = null;
    let dotTextures: DotTextures | null = null;
    if (this.roundDots) {
      dotTextures = inputs.dots;
      if (!dotTextures) throw new Error("round dots need the point set and its calibration");
      dots = this.dotPasses(Pipeline.roundDotPixels(this.style, this.dpi, inputs.zoom), renderer);
    }
    const stages: [string, () => void][] = [["scene", () => {
      const material = this.scenePass.material;
      // tangent-plane anti-aliasing builds its disc in object space (lib/stipple.glsl)
      setUniforms(material, { u_view_to_object: mat3(transpose3(upper3(framing.modelView))) });
      if (screenTexels(this.style)) {
        const texelPixels = dotPixelsFor(this.style, this.dpi) * this.scale;
        setUniforms(material, screenTexelUniforms(framing, this.renderSize, texelPixels));
      }
      this.scenePass.render(renderer, this.gbuffer, framing, noiseScale, noise);
    }]];
    // Post passes are scissored to the object's box on screen: bare paper needs no work.
    if (dots && dotTextures) {
      const box = this.screenBox(framing, 1);
      const density = dotTextures.density;
      // the cell scale is the default framing's whatever the view: the same dots for the same
      // object in every picture (render.py Renderer.__init__)
      const scale = {
        pixels: dots.dotPixels,
        cell: dotCell(inputs.reference, inputs.centre, inputs.radius, this.pictureSize[1],
                      dotPixelsFor(this.style, this.dpi) * this.scale),
      };
      const textures = dotTextures;
      const close = closeUp(framing, inputs.centre, inputs.radius, this.renderSize[1],
                            dots.dotPixels, scale.cell);
      stages.push(
        ["dots_search", () => dots.renderSearch(renderer, this.gbuffer, framing,
          dotUniforms(framing, this.renderSize, scale, tileCapacity(dots.tile), textures), box,
          close)],
        ["dots_compact", () => dots.renderCompact(renderer, this.gbuffer, framing, scale.cell,
                                                  density, box)],
        ["dots_thin", () => dots.renderThin(renderer, density, box)],
        ["dots_fill", () => dots.renderFill(renderer, this.gbuffer, density, box)],
      );
    }
    const silhouette = this.silhouette;
    if (silhouette) {
      const box = this.screenBox(framing, silhouette.reach[0] + silhouette.reach[1] + 1);
      // on the finished dots, or in place on the G-buffer's colour
      const target = () => (dots ? dots.picture : this.gbuffer.colourOnly(renderer));
      stages.push(["silhouettes", () => silhouette.render(renderer, target(), this.gbuffer.normal,
                                                           framing, box)]);
    }
    const ssaa = this.ssaa;
    if (ssaa) {
      const lineMargin = silhouette ? silhouette.reach[0] + silhouette.reach[1] : 0;
      const box = this.screenBox(framing, lineMargin + this.scale, this.scale);
      const colour = dots ? dots.picture.texture : this.gbuffer.colour;
      stages.push(["ssaa_resolve", () => ssaa.render(renderer, colour, box)]);
    }
    return stages;
  }

  draw(renderer: THREE.WebGLRenderer, inputs: FrameInputs): void {
    for (const [, run] of this.passes(renderer, inputs)) run();
    renderer.setRenderTarget(null);
  }

  // the RGBA8 target holding the finished picture (paper brightness, coverage)
  get output(): THREE.WebGLRenderTarget {
    if (this.ssaa) return this.ssaa.output;
    if (this.dots) return this.dots.picture;
    return this.gbuffer.target;
  }

  // where the picture starts in the output target: the guard band's width, but for the
  // supersampling resolve's output, which holds the picture alone
  private get outputOrigin(): number {
    return this.ssaa ? 0 : this.guard;
  }

  // The picture as rows top to bottom: grey (or grey and alpha), as render.py read() gives it.
  read(renderer: THREE.WebGLRenderer): { width: number; height: number; rgba: Uint8Array } {
    const [width, height] = this.size;
    const raw = new Uint8Array(width * height * 4);
    const origin = this.outputOrigin;
    renderer.readRenderTargetPixels(this.output, origin, origin, width, height, raw, undefined, 0);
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
    const origin = this.outputOrigin;
    gl.blitFramebuffer(origin, origin, origin + width, origin + height, 0, 0, width, height,
                       gl.COLOR_BUFFER_BIT, gl.NEAREST);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    renderer.resetState();
  }

  dispose(renderer: THREE.WebGLRenderer): void {
    this.dots?.dispose(renderer);
    this.silhouette?.dispose();
    this.ssaa?.dispose();
    this.gbuffer.dispose(renderer);
  }
}
