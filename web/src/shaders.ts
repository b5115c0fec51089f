// The package's own shaders, as `python -m stipple.gpu.programs --emit-all` resolved them for
// WebGL2 at build time (includes expanded, preamble written): a stage's source is its head,
// the option defines, then its body, exactly as gpu/programs.py build_source puts them.
import * as THREE from "three";
import manifest from "../generated/shaders.json";

export type Defines = Record<string, string | number | boolean | null | undefined>;
export type Stage = "vertex" | "fragment";

interface StageParts { head: string; body: string }
const programs = manifest.programs as unknown as Record<string, Record<Stage, StageParts>>;

export function programNames(): string[] {
  return Object.keys(programs);
}

// The `#define` lines of gpu/programs.py define_lines: sorted by name (code point order, as
// Python sorts), false and null leave a name undefined, true defines it as 1.
export function defineLines(defines: Defines): string {
  return Object.keys(defines)
    .sort((a, b) => (a < b ? -1 : a > b ? 1 : 0))
    .filter((key) => defines[key] !== false && defines[key] !== null && defines[key] !== undefined)
    .map((key) => `#define ${key} ${defines[key] === true ? 1 : defines[key]}\n`)
    .join("");
}

export function shaderSource(name: string, stage: Stage, defines: Defines = {}): string {
  const program = programs[name];
  if (!program) throw new Error(`no shader program ${name} in the build`);
  return program[stage].head + defineLines(defines) + program[stage].body;
}

// three.js writes the version line itself for glslVersion GLSL3, and into a RawShaderMaterial
// nothing else but two defines that name the program (SHADER_TYPE, SHADER_NAME): hand it the
// source without its first line, so that beside those two lines the driver compiles the source
// above byte for byte (tests/test_viewer.py compares it with Python's build_source).
const VERSION_LINE = `#version ${THREE.GLSL3}\n`;

function withoutVersion(source: string): string {
  if (!source.startsWith(VERSION_LINE)) {
    throw new Error(`shader source does not start with ${VERSION_LINE.trim()}`);
  }
  return source.slice(VERSION_LINE.length);
}

export interface MaterialOptions {
  uniforms?: Record<string, THREE.IUniform>;
  blending?: THREE.Blending;
  side?: THREE.Side;
  depthTest?: boolean;
  depthWrite?: boolean;
}

export function makeMaterial(name: string, defines: Defines, options: MaterialOptions = {})
    : THREE.RawShaderMaterial {
  const material = new THREE.RawShaderMaterial({
    glslVersion: THREE.GLSL3,
    vertexShader: withoutVersion(shaderSource(name, "vertex", defines)),
    fragmentShader: withoutVersion(shaderSource(name, "fragment", defines)),
    uniforms: options.uniforms ?? {},
    blending: options.blending ?? THREE.NoBlending,
    side: options.side ?? THREE.DoubleSide,
    depthTest: options.depthTest ?? false,
    depthWrite: options.depthWrite ?? false,
  });
  material.depthFunc = THREE.LessDepth; // GL_LESS, as moderngl's default
  material.name = name;
  return material;
}

// Set the uniforms a material declares; values for uniforms a variant lacks are ignored by
// three.js, as gpu/programs.py set_uniforms ignores them.
export function setUniforms(material: THREE.RawShaderMaterial, values: Record<string, unknown>) {
  for (const [key, value] of Object.entries(values)) {
    const uniform = material.uniforms[key];
    if (uniform) uniform.value = value;
    else material.uniforms[key] = { value };
  }
}
