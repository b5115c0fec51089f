// passes/dots.py DotPasses (--dots round): the G-buffer becomes discs on the page. search (full
// resolution, where the scene drew: each pixel's dot record, dots/search.glsl) -> compact (tile
// resolution: each tile's four most needed records, dots/compact.glsl) -> thin
// (THIN_ROUNDS greedy rounds and a last one, ping-ponging between two RGBA32UI tile targets
// with DOT_BORDER empty tiles around the grid, dots/thin.glsl; only on the tiles that hold a
// dot, which the compaction marks in a tile-resolution depth buffer) -> fill (full
// resolution, where the scene drew: a depth test GREATER against the G-buffer's depth,
// dots/fill.glsl). The tile size is a define, so every loop has a fixed length, as in Python.
import * as THREE from "three";
import { invert, transpose3, upper3, type Framing } from "../camera";
import { schema } from "../schema";
import { makeMaterial, setUniforms, type Defines } from "../shaders";
import { Drawable, fullscreenTriangle, mat3, mat4, pixelWorld, sharedTarget } from "./common";
import { viewUniforms } from "./silhouette";
import type { GBuffer } from "./gbuffer";

const { DOT_BORDER, DOT_EMPTY, THIN_ROUNDS, TILE_ROOM } = schema.constants;
const EMPTY_TILE = new Uint32Array([DOT_EMPTY, DOT_EMPTY, DOT_EMPTY, DOT_EMPTY]);

type Box = [number, number, number, number];

// dots.py tile_size: pixels per tile side, a dot diameter and one pixel for an anti-aliased edge
export function tileSize(dotPixels: number, analytic: boolean): number {
  return Math.max(Math.ceil(dotPixels + (analytic ? 1 : 0)), 1);
}

// dots.py tile_capacity: dots per pixel the tiles hold with room to spare (u_dot_capacity)
export function tileCapacity(tile: number): number {
  return (4 * TILE_ROOM) / (tile * tile);
}

function tileTarget(width: number, height: number): THREE.WebGLRenderTarget {
  const target = new THREE.WebGLRenderTarget(width, height, {
    depthBuffer: false, stencilBuffer: false, generateMipmaps: false,
    type: THREE.UnsignedIntType, format: THREE.RGBAIntegerFormat, internalFormat: "RGBA32UI",
    minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
  });
  target.texture.colorSpace = THREE.NoColorSpace;
  return target;
}

export interface DotOptions {
  analytic: boolean;
  threeTone: boolean;
  thinned: boolean;        // false: white noise, drawn as the points fall
  linearPicture: boolean;  // the ssaa resolve reads the picture with bilinear taps
  searchDefines: Defines;  // the style's (styleDefines), for the search
}

export class DotPasses {
  static readonly shaders = ["dots/search.glsl", "dots/compact.glsl", "dots/thin.glsl",
                             "dots/fill.glsl"];
  readonly tile: number;
  readonly tiles: [number, number];
  readonly picture: THREE.WebGLRenderTarget;
  readonly search: Drawable;
  private searchClose: Drawable | null = null;  // the close-up variant, made on first use
  private readonly searchDefines: Defines;
  // the colour target's layout with each pixel's dot record (dots/search.glsl)
  private readonly records: THREE.WebGLRenderTarget;
  private readonly ping: THREE.WebGLRenderTarget;
  private readonly pong: THREE.WebGLRenderTarget;
  private readonly compact: Drawable;
  private readonly thin: Drawable;
  private readonly thinLast: Drawable;
  private readonly fill: Drawable;
  // dots.py tile_depth: which tiles hold a dot, the compaction's depth (0, and 1 where none);
  // its colour is never drawn
  private readonly tileMask: THREE.WebGLRenderTarget;
  // the tile targets with the tile mask's depth, made on first use (dots.py compact_target and
  // the rounds' targets)
  private readonly maskedTargets = new Map<THREE.WebGLRenderTarget,
    { target: THREE.WebGLRenderTarget; framebuffer: WebGLFramebuffer }>();
  // the records' and the picture's targets with the scene's depth (dots.py fill_target)
  private readonly depthTargets = new Map<THREE.WebGLRenderTarget,
    { target: THREE.WebGLRenderTarget; framebuffer: WebGLFramebuffer }>();
  private result: THREE.WebGLRenderTarget; // the tiles the fill reads: where the last round wrote

  constructor(readonly size: [number, number], readonly dotPixels: number,
              private readonly options: DotOptions) {
    this.tile = tileSize(dotPixels, options.analytic);
    this.tiles = [Math.ceil(size[0] / this.tile), Math.ceil(size[1] / this.tile)];
    const bordered = [this.tiles[0] + 2 * DOT_BORDER, this.tiles[1] + 2 * DOT_BORDER];
    this.ping = tileTarget(bordered[0], bordered[1]);
    this.pong = tileTarget(bordered[0], bordered[1]);
    this.tileMask = new THREE.WebGLRenderTarget(bordered[0], bordered[1], {
      depthBuffer: true, stencilBuffer: false, generateMipmaps: false,
      type: THREE.UnsignedByteType, format: THREE.RedFormat,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
    });
    const filter = options.linearPicture ? THREE.LinearFilter : THREE.NearestFilter;
    this.picture = new THREE.WebGLRenderTarget(size[0], size[1], {
      depthBuffer: false, stencilBuffer: false, generateMipmaps: false,
      type: THREE.UnsignedByteType, format: THREE.RGBAFormat, minFilter: filter, magFilter: filter,
    });
    this.picture.texture.colorSpace = THREE.NoColorSpace;
    this.records = new THREE.WebGLRenderTarget(size[0], size[1], {
      depthBuffer: false, stencilBuffer: false, generateMipmaps: false,
      type: THREE.UnsignedByteType, format: THREE.RGBAFormat,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
    });
    this.records.texture.colorSpace = THREE.NoColorSpace;
    // and the style's defines lib/dot_tone.glsl reads (passes/shading.py TONE_DEFINES)
    const tone = Object.fromEntries(schema.constants.TONE_DEFINES.map(
      (name) => [name, options.searchDefines[name]]));
    const defines = { DOT_TILE: this.tile, TONE_THREE: options.threeTone,
                      DOTS_UNTHINNED: !options.thinned, ...tone };
    const pass = (shader: string, extra: Record<string, boolean> = {}, depth = false,
                  depthWrite = false) =>
      new Drawable(fullscreenTriangle(), makeMaterial(shader, { ...defines, ...extra },
                                                      { depthTest: depth, depthWrite }));
    this.searchDefines = { ...options.searchDefines, FULLSCREEN_FAR: true };
    this.search = DotPasses.searchPass(this.searchDefines);
    // the compaction writes the tile mask (the test passing all); the rounds are tested
    // against it, the triangle at depth 0.5: GREATER passes where a tile holds a dot
    this.compact = pass("dots/compact.glsl", {}, true, true);
    this.compact.material.depthFunc = THREE.AlwaysDepth;
    this.thin = pass("dots/thin.glsl", {}, true);
    this.thinLast = pass("dots/thin.glsl", { THIN_LAST: true }, true);
    for (const round of [this.thin, this.thinLast]) {
      round.material.depthFunc = THREE.GreaterDepth;
    }
    this.fill = pass("dots/fill.glsl", { AA_ANALYTIC: options.analytic, FULLSCREEN_FAR: true }, true);
    this.fill.material.depthFunc = THREE.GreaterDepth;
    this.result = this.ping;
  }

  // dots.py tile_box: the texels of the tiles holding the pixels of ``box``, one tile around,
  // in the bordered tile textures
  tileBox(box: Box | null): Box {
    if (box === null) return [DOT_BORDER, DOT_BORDER, this.tiles[0], this.tiles[1]];
    const tile = this.tile;
    const x0 = Math.max(Math.floor(box[0] / tile) - 1, 0), y0 = Math.max(Math.floor(box[1] / tile) - 1, 0);
    const x1 = Math.min(Math.ceil((box[0] + box[2]) / tile) + 1, this.tiles[0]);
    const y1 = Math.min(Math.ceil((box[1] + box[3]) / tile) + 1, this.tiles[1]);
    return [x0 + DOT_BORDER, y0 + DOT_BORDER, Math.max(x1 - x0, 0), Math.max(y1 - y0, 0)];
  }

  private draw(renderer: THREE.WebGLRenderer, pass: Drawable, target: THREE.WebGLRenderTarget,
               box: Box | null, values: Record<string, unknown>): void {
    target.scissorTest = box !== null;
    if (box) target.scissor.set(...box);
    setUniforms(pass.material, values);
    renderer.setRenderTarget(target);
    pass.render(renderer);
    target.scissorTest = false;
  }

  // dots.py _draw_depth_tested: ``pass`` into ``colour`` cleared whole (the compaction reads a
  // pixel beyond the box's tiles) to ``clear``, only where the scene drew (a depth test GREATER:
  // a software rasteriser skips bare paper before shading it)
  private drawDepthTested(renderer: THREE.WebGLRenderer, pass: Drawable,
                          colour: THREE.WebGLRenderTarget, gbuffer: GBuffer, clear: number,
                          box: Box | null, values: Record<string, unknown>): void {
    let made = this.depthTargets.get(colour);
    if (!made) {
      made = sharedTarget(renderer, colour, gbuffer.target);
      this.depthTargets.set(colour, made);
    }
    colour.scissorTest = false;
    renderer.setRenderTarget(colour);
    renderer.setClearColor(clear, 0);
    renderer.clear(true, false, false);
    this.draw(renderer, pass, made.target, box, values);
  }

  private masked(renderer: THREE.WebGLRenderer, tiles: THREE.WebGLRenderTarget)
      : THREE.WebGLRenderTarget {
    let made = this.maskedTargets.get(tiles);
    if (!made) {
      made = sharedTarget(renderer, tiles, this.tileMask);
      this.maskedTargets.set(tiles, made);
    }
    return made.target;
  }

  // dots.py _pixel_values: what lib/view_position.glsl needs to place a pixel's surface point
  // and ray, and lib/dot_tone.glsl the object units it spans
  private pixelValues(framing: Framing): Record<string, unknown> {
    return { u_target_size: new THREE.Vector2(this.size[0], this.size[1]),
             u_pixel_world: new THREE.Vector2(...pixelWorld(framing.projection, this.size[1])),
             ...viewUniforms(framing.projection) };
  }

  private toneValues(density: THREE.Texture): Record<string, unknown> {
    return { u_dot_diameter: this.dotPixels, t_dot_density: density };
  }

  private static searchPass(defines: Defines): Drawable {
    const search = new Drawable(fullscreenTriangle(), makeMaterial(
      "dots/search.glsl", defines, { depthTest: true, depthWrite: false }));
    search.material.depthFunc = THREE.GreaterDepth;
    return search;
  }

  // The dot records, where the scene drew (a depth test GREATER, as the fill). The point set,
  // the calibration and the view's uniforms of the search (common.ts dotUniforms) come from
  // the caller in ``values``, as in Python; ``closeUp`` (renderer.ts closeUp) runs the
  // search's variant that blends in finer copies of the point set (passes/dots.py
  // search_program).
  renderSearch(renderer: THREE.WebGLRenderer, gbuffer: GBuffer, framing: Framing,
               values: Record<string, unknown>, box: Box | null, closeUp: boolean): void {
    let search = this.search;
    if (closeUp) {
      this.searchClose ??= DotPasses.searchPass({ ...this.searchDefines,
                                                  DOT_FINER_COPIES: true });
      search = this.searchClose;
    }
    this.drawDepthTested(renderer, search, this.records, gbuffer, 0x000000, box, {
      ...values, t_colour: gbuffer.colour, t_normal: gbuffer.normal,
      u_camera_to_object: mat4(invert(framing.modelView)),
      u_view_to_object: mat3(transpose3(upper3(framing.modelView))),
      ...this.pixelValues(framing),
    });
  }

  // each tile's dots from the search's records; ``framing`` the search's, for each tile's ray,
  // and ``cell`` its finest cells (common.ts DotScale), for the tone's level phase
  renderCompact(renderer: THREE.WebGLRenderer, gbuffer: GBuffer, framing: Framing,
                cell: number, density: THREE.Texture, box: Box | null): void {
    const gl = renderer.getContext() as WebGL2RenderingContext;
    for (const target of [this.ping, this.pong]) {
      // every tile outside the box must read as empty to the passes after
      target.scissorTest = false;
      renderer.setRenderTarget(target);
      gl.clearBufferuiv(gl.COLOR, 0, EMPTY_TILE);
    }
    // and be marked empty
    this.tileMask.scissorTest = false;
    renderer.setRenderTarget(this.tileMask);
    renderer.clear(false, true, false);
    this.draw(renderer, this.compact, this.masked(renderer, this.ping), this.tileBox(box), {
      ...this.toneValues(density), t_colour: this.records.texture, t_normal: gbuffer.normal,
      ...this.pixelValues(framing), u_cell: cell,
    });
  }

  // the thinning rounds, ping-ponging between the two tile targets
  renderThin(renderer: THREE.WebGLRenderer, density: THREE.Texture, box: Box | null): void {
    const tiles = this.tileBox(box);
    let source = this.ping, target = this.pong;
    const rounds = this.options.thinned ? THIN_ROUNDS + 1 : 0;
    for (let round = 0; round < rounds; round++) {
      const pass = round === THIN_ROUNDS ? this.thinLast : this.thin;
      this.draw(renderer, pass, this.masked(renderer, target), tiles,
                { ...this.toneValues(density), t_tiles: source.texture });
      [source, target] = [target, source];
    }
    this.result = source;
  }

  // The picture, drawn only where the scene drew (the depth test lets a software rasteriser
  // skip bare paper before shading it); dots end at the outline.
  renderFill(renderer: THREE.WebGLRenderer, gbuffer: GBuffer, density: THREE.Texture,
             box: Box | null): void {
    this.drawDepthTested(renderer, this.fill, this.picture, gbuffer, 0xffffff, box, {
      ...this.toneValues(density), t_colour: gbuffer.colour, t_tiles: this.result.texture,
    });
  }

  dispose(renderer: THREE.WebGLRenderer): void {
    for (const pass of [this.search, this.compact, this.thin, this.thinLast, this.fill]) {
      pass.dispose();
    }
    this.searchClose?.dispose();
    const gl = renderer.getContext() as WebGL2RenderingContext;
    for (const made of [...this.depthTargets.values(), ...this.maskedTargets.values()]) {
      gl.deleteFramebuffer(made.framebuffer);
    }
    this.depthTargets.clear();
    this.maskedTargets.clear();
    for (const target of [this.ping, this.pong, this.picture, this.records, this.tileMask]) {
      target.dispose();
    }
  }
}
