// The Style, Camera and VolumeOptions fields as Python describes them (stipple.viewer.schema,
// written at build time): the panel, the style files and the shader switches come from here,
// so a field added to the dataclass appears in the viewer without code of its own.
import { parse as parseToml, stringify as stringifyToml } from "smol-toml";
import schemaJson from "../generated/schema.json";

export type FieldKind = "choice" | "bool" | "float" | "int" | "vector" | "length" | "aa"
  | "size" | "span" | "list" | "text";
export type Value = string | number | boolean | number[] | string[] | null;

export interface FieldInfo {
  name: string;
  flag: string;
  help: string;
  metavar: string;
  default: Value;
  negatable: boolean;
  multiple: boolean;
  kind: FieldKind;
  choices?: string[];
  min?: number | null;
  max?: number | null;
  min_open?: boolean;
  length?: number;
}

interface Schema {
  version: number;
  style: FieldInfo[];
  camera: FieldInfo[];
  volume: FieldInfo[];
  presets: Record<string, { description: string; style: Record<string, Value> }>;
  // a define's value: true, or the text Python's define_lines writes for it
  defines: { keys: string[]; table: Record<string, Record<string, string | true>> };
  constants: {
    MAX_RANGES: number; BRICK_SIZE: number;
    DOT_BORDER: number; DOT_EMPTY: number; THIN_ROUNDS: number; TILE_ROOM: number;
    TONE_DEFINES: string[];
    LATTICE_ROTATION: number[]; DOT_CELLS: number; FINEST_CELL_PIXELS: number;
    DENSEST_SPACING: number; ZOOM_IN_ROOM: number; FINER_COPIES_FROM: number;
    DOT_PIXELS_RANGE: [number, number];
    CALIBRATION_SIZES: number[];
  };
}

export const schema = schemaJson as unknown as Schema;
export type Style = Record<string, Value>;

export function defaults(fields: FieldInfo[]): Style {
  return Object.fromEntries(fields.map((f) => [f.name, structuredClone(f.default)]));
}

export function styleField(name: string): FieldInfo | undefined {
  return schema.style.find((f) => f.name === name);
}

// Compile-time switches of a style, as passes/shading.py style_defines gives them (the set
// ones: true, or the value's text, e.g. the point set's DOT_CELLS).
export function styleDefines(style: Style): Record<string, string | true> {
  const key = schema.defines.keys.map((k) => String(style[k])).join("|");
  const defines = schema.defines.table[key];
  if (!defines) throw new Error(`no shader variant for ${key}`);
  return { ...defines };
}

// -- checking values as style.py's parsers do ---------------------------------------------

const LENGTH = /^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(px|mm|in)?\s*$/;

export class StyleError extends Error {}

export function checkValue(f: FieldInfo, value: unknown, where = f.flag): Value {
  const fail = (what: string): never => {
    throw new StyleError(`${where} must be ${what}, got ${JSON.stringify(value)}`);
  };
  if (value === null && f.default === null) return null;
  switch (f.kind) {
    case "choice":
    case "aa": {
      let text = typeof value === "string" ? value.trim().toLowerCase() : value;
      if (f.kind === "aa" && typeof text === "string" && AA_DEFAULT_COUNT[text]) {
        text = `${text}:${AA_DEFAULT_COUNT[text]}`; // a bare ssaa gets its default count
      }
      if (typeof text !== "string" || !f.choices!.includes(text)) {
        return fail(`one of ${f.choices!.join(", ")}`);
      }
      return text;
    }
    case "bool":
      if (typeof value !== "boolean") return fail("true or false");
      return value;
    case "float":
    case "int": {
      const number = typeof value === "string" && value.trim() !== "" ? Number(value) : value;
      if (typeof number !== "number" || !Number.isFinite(number)) return fail("a finite number");
      if (f.kind === "int" && !Number.isInteger(number)) return fail("an integer");
      if (f.min != null && (number < f.min || (f.min_open && number === f.min))) {
        return fail(`${f.min_open ? ">" : ">="} ${f.min}`);
      }
      if (f.max != null && number > f.max) return fail(`<= ${f.max}`);
      return number;
    }
    case "vector": {
      const parts = typeof value === "string" ? value.split(",").map(Number)
        : Array.isArray(value) ? value.map(Number) : [];
      if (parts.length !== f.length || !parts.every(Number.isFinite)) {
        return fail(`${f.length} comma-separated finite numbers`);
      }
      return parts;
    }
    case "length": {
      const text = typeof value === "number" ? String(value) : value;
      const match = typeof text === "string" ? LENGTH.exec(text) : null;
      if (!match || !(Number(match[1]) > 0)) return fail("a positive length such as 1.5 or 0.2mm");
      return !match[2] || match[2] === "px" ? Number(match[1]) : `${match[1]}${match[2]}`;
    }
    default:
      return value as Value;
  }
}

const AA_DEFAULT_COUNT: Record<string, number> = { ssaa: 2, msaa: 4, tangent: 8 };

// A length in pixels: print units need a DPI (style.py length_to_pixels).
export function lengthToPixels(value: Value, dpi: number | null, what: string): number {
  if (typeof value === "number") return value;
  const text = String(value);
  const number = Number(text.slice(0, -2));
  const unit = text.slice(-2);
  if (dpi === null) throw new StyleError(`${what} ${text} is in print units: set a DPI`);
  return unit === "mm" ? (number / 25.4) * dpi : number * dpi;
}

// -- style files: the TOML/JSON that `stipple render --style FILE` reads ------------------

// A style from a file's mapping, as style.py _style_from_mapping reads it: dashes or
// underscores, `description` ignored, unknown names refused, a lone gamma selects its model.
export function styleFromMapping(data: unknown, where: string): Style {
  if (typeof data !== "object" || data === null || Array.isArray(data)) {
    throw new StyleError(`${where}: a style file must hold a table of parameters`);
  }
  const entries = Object.entries(data as Record<string, unknown>)
    .map(([k, v]) => [k.replace(/-/g, "_"), v] as const)
    .filter(([k]) => k !== "description");
  const style = defaults(schema.style);
  for (const [key, value] of entries) {
    const f = styleField(key);
    if (!f) {
      const known = schema.style.map((x) => x.name).sort().join(", ");
      throw new StyleError(`${where}: unknown style parameter '${key}' (known: ${known})`);
    }
    try {
      style[key] = checkValue(f, value);
    } catch (error) {
      throw new StyleError(`${where}: ${(error as Error).message}`);
    }
  }
  if (entries.some(([k]) => k === "gamma") && !entries.some(([k]) => k === "lighting")) {
    style.lighting = "gamma";
  }
  return style;
}

export function parseStyleFile(text: string, fileName: string): Style {
  let data: unknown;
  try {
    data = fileName.toLowerCase().endsWith(".json") ? JSON.parse(text) : parseToml(text);
  } catch (error) {
    const first = String((error as Error).message ?? error).split("\n")[0];
    throw new StyleError(`malformed style file ${fileName}: ${first}`);
  }
  return styleFromMapping(data, fileName);
}

// Style.to_dict: every field that is set, tuples as arrays.
export function styleToMapping(style: Style): Record<string, Exclude<Value, null>> {
  const out: Record<string, Exclude<Value, null>> = {};
  for (const f of schema.style) {
    const value = style[f.name];
    if (value !== null && value !== undefined) out[f.name] = value;
  }
  return out;
}

export function styleToToml(style: Style, description?: string): string {
  const mapping: Record<string, unknown> = description ? { description } : {};
  Object.assign(mapping, styleToMapping(style));
  return stringifyToml(mapping) + "\n";
}

export function styleToJson(style: Style): string {
  return JSON.stringify(styleToMapping(style), null, 2) + "\n";
}
