// passes/silhouette_pass.py: edges from the normal and view depth of the G-buffer
// (post/silhouette.glsl), darkening the colour target in place, by blending, where lines are
// (black lines unblended: the same pixels).
import * as THREE from "three";
import type { Framing, Mat4 } from "../camera";
import type { Style } from "../schema";
import { makeMaterial, setUniforms } from "../shaders";
import { Drawable, fullscreenTriangle } from "./common";

// Pixels before and after a pixel that the edge test compares (silhouette_pass.py line_reach).
export function lineReach(linePixels: number): [number, number] {
  const width = Math.max(1, Math.floor(linePixels + 0.5));
  return [Math.floor(width / 2), width - Math.floor(width / 2)];
}

export function diagonalReach(linePixels: number): [number, number] | null {
  return linePixels < 2.5 ? null : lineReach(linePixels / Math.SQRT2);
}

// silhouette_pass.py view_uniforms
export function viewUniforms(p: Mat4): Record<string, unknown> {
  const perspective = p[14] !== 0;
  const toDistance = perspective ? [p[11], 0, p[10], 1] : [p[11], -1, p[10], 0];
  return {
    u_depth_to_distance: new THREE.Vector4(...toDistance),
    u_ndc_to_view: new THREE.Vector3(1 / p[0], 1 / p[5], perspective ? 1 : 0),
  };
}

export class SilhouettePass {
  static readonly shader = "post/silhouette.glsl";
  readonly reach: [number, number];
  private readonly drawable: Drawable;

  constructor(private readonly style: Style, private readonly size: [number, number],
              linePixels: number) {
    this.reach = lineReach(linePixels);
    const diagonal = diagonalReach(linePixels);
    const material = makeMaterial(SilhouettePass.shader, {
      DEPTH_FROM_TEXTURE: false, // both scene passes write the view depth
      DIAGONAL_REACH: diagonal !== null,
      DIAGONAL_REACH_BEFORE: diagonal ? diagonal[0] : null,
      DIAGONAL_REACH_AFTER: diagonal ? diagonal[1] : null,
    }, {
      // colour *= 1 - darkness; coverage = max(coverage, line)
      blending: THREE.CustomBlending,
    });
    material.blendEquation = material.blendEquationAlpha = THREE.AddEquation;
    material.blendSrc = THREE.DstColorFactor;
    material.blendDst = THREE.ZeroFactor;
    material.blendSrcAlpha = THREE.OneFactor;
    material.blendDstAlpha = THREE.OneMinusSrcAlphaFactor;
    this.drawable = new Drawable(fullscreenTriangle(), material);
  }

  // Lines darken ``target`` in place (the G-buffer's colour alone, or the round dots' picture),
  // from the G-buffer's ``normal`` and view depth.
  render(renderer: THREE.WebGLRenderer, target: THREE.WebGLRenderTarget, normal: THREE.Texture,
         framing: Framing, box: [number, number, number, number] | null): void {
    // black lines replace what is under them, unblended (silhouette_pass.py render)
    this.drawable.material.blending = (this.style.line_darkness as number) >= 1
      ? THREE.NoBlending : THREE.CustomBlending;
    target.scissorTest = box !== null;
    if (box) target.scissor.set(...box);
    setUniforms(this.drawable.material, {
      t_normal: normal,
      ...viewUniforms(framing.projection),
      u_target_size: new THREE.Vector2(...this.size),
      u_reach: this.reach,
      u_edge_normal: this.style.edge_normal,
      u_edge_depth: this.style.edge_depth,
      u_line_darkness: this.style.line_darkness,
    });
    renderer.setRenderTarget(target);
    this.drawable.render(renderer);
    target.scissorTest = false;
  }

  dispose(): void { this.drawable.dispose(); }
}
