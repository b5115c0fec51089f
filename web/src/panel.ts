// The panel, generated from the field descriptions Python exports (schema.ts): one control per
// Style, Camera and VolumeOptions field, so a new field appears here without code of its own.
// The only viewer-side table is presentation: slider spans and steps where a field's own
// bounds are too wide to slide over.
import GUI, { type Controller } from "lil-gui";
import type { FieldInfo, Value } from "./schema";

const HINTS: Record<string, { min?: number; max?: number; step?: number }> = {
  gamma: { min: 0.1, max: 6, step: 0.05 },
  dot_size: { min: 0.5, max: 16, step: 0.05 },
  line_width: { min: 0.5, max: 8, step: 0.05 },
  edge_depth: { min: 0.001, max: 0.5, step: 0.001 },
  noise_scale: { min: 1, max: 1024, step: 1 },
  light: { min: -2, max: 2, step: 0.01 },
  view: { min: -180, max: 180, step: 0.5 },
  zoom: { min: 0.05, max: 20, step: 0.01 },
  iso: { step: 1 },
};

export interface FieldBinding {
  get(name: string): Value;
  set(name: string, value: Value): void; // may throw: the panel shows the message
  px?(name: string, value: Value): number; // a length in pixels, for the slider
}

export class GeneratedFolder {
  readonly folder: GUI;
  private readonly proxy: Record<string, any> = {};
  private readonly controllers: Controller[] = [];
  private readonly fields: FieldInfo[];

  constructor(parent: GUI, title: string, fields: FieldInfo[], private readonly binding: FieldBinding,
              private readonly report: (error: unknown) => void,
              options: { skip?: string[]; choices?: Record<string, string[]> } = {}) {
    this.folder = parent.addFolder(title);
    this.fields = fields.filter((f) => !(options.skip ?? []).includes(f.name));
    this.fill();
    for (const f of this.fields) this.add(f, options.choices?.[f.name]);
    this.refresh();
  }

  private commit(f: FieldInfo, value: Value): void {
    try {
      this.binding.set(f.name, value);
    } catch (error) {
      this.report(error);
    }
    this.refresh();
  }

  private numberController(f: FieldInfo, key: string, onChange: (v: number) => void): Controller {
    const hint = HINTS[f.name] ?? {};
    const lo = hint.min ?? (f.min ?? undefined);
    const hi = hint.max ?? (f.max ?? undefined);
    const slides = lo !== undefined && hi !== undefined && hi - lo <= 1024;
    const step = hint.step ?? (f.kind === "int" ? 1 : slides ? (hi! - lo!) / 1000 : 0.01);
    const controller = slides ? this.folder.add(this.proxy, key, lo, hi, step)
      : this.folder.add(this.proxy, key).step(step);
    return controller.onFinishChange(onChange);
  }

  private add(f: FieldInfo, choices?: string[]): void {
    const label = f.name.replace(/_/g, " ");
    let controller: Controller;
    switch (f.kind) {
      case "choice":
      case "aa":
        controller = this.folder.add(this.proxy, f.name, choices ?? f.choices!)
          .onChange((v: string) => this.commit(f, v));
        break;
      case "bool":
        controller = this.folder.add(this.proxy, f.name).onChange((v: boolean) => this.commit(f, v));
        break;
      case "float":
      case "int":
      case "length":
        if (f.default === null) { // an optional number: a switch beside it
          const flagKey = `${f.name}?`;
          const toggle = this.folder.add(this.proxy, flagKey).name(`${label}: set`)
            .onChange((on: boolean) => this.commit(f, on ? this.proxy[f.name] : null));
          this.controllers.push(toggle);
          toggle.domElement.title = f.help;
        }
        controller = this.numberController(f, f.name, (v) => this.commit(f, v));
        break;
      case "vector":
      case "size": {
        const n = f.kind === "size" ? 2 : f.length!;
        const parts = f.kind === "size" ? ["width", "height"] : n === 3 ? ["x", "y", "z"] : ["azimuth", "elevation"];
        for (let i = 0; i < n; i++) {
          const key = `${f.name}.${i}`;
          const c = this.numberController({ ...f, kind: f.kind === "size" ? "int" : "float" }, key, () => {
            const values = parts.map((_, k) => this.proxy[`${f.name}.${k}`]);
            this.commit(f, values);
          }).name(`${label} ${parts[i]}`);
          c.domElement.title = f.help;
          this.controllers.push(c);
        }
        return;
      }
      default: // span, list, text: typed in as on the command line
        controller = this.folder.add(this.proxy, f.name).onFinishChange((v: string) =>
          this.commit(f, v.trim() === "" ? (f.kind === "list" ? [] : null) : v));
    }
    controller.name(label);
    controller.domElement.title = `${f.flag}: ${f.help}`;
    this.controllers.push(controller);
  }

  // the controls show the values the binding holds
  refresh(): void {
    this.fill();
    for (const c of this.controllers) c.updateDisplay();
  }

  private fill(): void {
    for (const f of this.fields) {
      const value = this.binding.get(f.name);
      if (f.kind === "vector" || f.kind === "size") {
        (value as number[]).forEach((v, i) => { this.proxy[`${f.name}.${i}`] = v; });
      } else if (f.kind === "length") {
        this.proxy[f.name] = this.binding.px ? this.binding.px(f.name, value) : value;
      } else if (f.kind === "span") {
        this.proxy[f.name] = value === null ? "" : (value as number[]).join(":");
      } else if (f.kind === "list") {
        this.proxy[f.name] = (value as unknown as string[]).join(" ");
      } else if (f.default === null) {
        this.proxy[`${f.name}?`] = value !== null;
        if (value !== null) this.proxy[f.name] = value;
        else if (this.proxy[f.name] === undefined) this.proxy[f.name] = (HINTS[f.name]?.min ?? f.min ?? 0) || 1;
      } else {
        this.proxy[f.name] = value;
      }
    }
  }
}
