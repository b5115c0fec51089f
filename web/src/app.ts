// The viewer: one model (mesh or volume), one style, one view, drawn by the passes of
// renderer.ts whenever something changes; the panel, files, export and the test hooks.
import GUI from "lil-gui";
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { fitDistance, frame, viewDirection, type CameraParams, type Vec3 } from "./camera";
import { loadFile, InputError, suffixOf } from "./loaders";
import { noiseTextures, setNoiseFilter, type NoiseTextures } from "./noise";
import { densityTexture, pointTexture, type DotTextures } from "./pointset";
import { GeneratedFolder } from "./panel";
import { flatMesh, meshGeometry, SurfacePass, ViewOrder } from "./passes/surface";
import { VolumePass } from "./passes/volume";
import { download, encodePng } from "./png";
import { Pipeline, roundDots, type FrameInputs, type ScenePass } from "./renderer";
import { decodeScene, type MeshData, type SceneData } from "./scene";
import {
  checkValue, defaults, lengthToPixels, parseStyleFile, schema, StyleError, styleToJson, styleToToml,
  type Style, type Value,
} from "./schema";
import { FrameTimer } from "./timer";
import {
  drawnExtent, occupancy, parseRanges, parseSpan, resolveMapping, texelRamp, texelRanges,
  VolumeField, type VolumeOptions,
} from "./volume";

interface MeshBuffers {
  geometry: THREE.BufferGeometry;
  order: ViewOrder;
}

interface LoadedScene {
  data: SceneData;
  // meshes: the geometry, smooth and flat (made on first use), and the box around the mesh
  smooth?: MeshBuffers;
  flat?: MeshBuffers;
  bounds?: [number[], number[]];
  // volumes: the prepared field, and the framing of the current volume options
  field?: VolumeField;
  volumeFrame?: { key: string; value: ReturnType<typeof volumeFrameOf> };
}

function meshBuffers(mesh: MeshData): MeshBuffers {
  const geometry = meshGeometry(mesh);
  return { geometry, order: new ViewOrder(geometry, mesh.positions, mesh.indices) };
}

function volumeFrameOf(field: VolumeField, options: VolumeOptions) {
  const mapping = resolveMapping(options, field);
  return { mapping, ...drawnExtent(field, mapping) };
}

type VolumeState = Omit<VolumeOptions, "ranges"> & { ranges: string[] };

const fmt = (v: number, digits = 4) => String(Number(v.toFixed(digits)));

export class Viewer {
  readonly renderer: THREE.WebGLRenderer;
  readonly gl: WebGL2RenderingContext;
  readonly timer: FrameTimer;
  style: Style = defaults(schema.style);
  camera: CameraParams = defaults(schema.camera) as unknown as CameraParams;
  volume: VolumeState = defaults(schema.volume) as unknown as VolumeState;
  pan: Vec3 = [0, 0, 0];
  dpi: number | null = null;
  preset = "stipple";
  served = false;
  scene: LoadedScene | null = null;
  message = "";  // what went wrong, shown until the next success
  notice = "";   // information for the user (the camera's flags)
  warnings: string[] = [];
  filesOpened = 0; // files taken in, read or refused
  private fixedSize: [number, number] | null = null;
  private pipeline: Pipeline | null = null;
  private pipelineKey = "";
  private scenePass: ScenePass | null = null;
  private scenePassKey = "";
  private noise: NoiseTextures | null = null;
  private dirty = true;
  private drawing = false;
  private drawFailed = false;
  private drawn = 0;
  private readonly orbitCamera = new THREE.PerspectiveCamera();
  private readonly orbit: OrbitControls;
  private syncingOrbit = false;
  gui: GUI | null = null;
  private folders: GeneratedFolder[] = [];
  private volumeFolder: GeneratedFolder | null = null;
  private listeners: (() => void)[] = [];

  constructor(readonly canvas: HTMLCanvasElement) {
    this.renderer = new THREE.WebGLRenderer({
      canvas, antialias: false, alpha: false, depth: false, stencil: false,
      // clears are not premultiplied: paper is (1, 1, 1, 0), as in passes/gbuffer.py
      premultipliedAlpha: false,
      preserveDrawingBuffer: true, powerPreference: "high-performance",
    });
    this.renderer.autoClear = false;
    this.renderer.debug.checkShaderErrors = true;
    this.gl = this.renderer.getContext() as WebGL2RenderingContext;
    this.timer = new FrameTimer(this.gl);
    this.orbit = new OrbitControls(this.orbitCamera, canvas);
    this.orbit.enableDamping = false;
    this.orbit.addEventListener("change", () => this.readOrbit());
    this.canvas.addEventListener("dblclick", () => this.resetView());
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    this.applyPreset("stipple");
  }

  // -- state ------------------------------------------------------------------------------

  get size(): [number, number] {
    return this.camera.size;
  }

  private resize(): void {
    if (this.fixedSize) return;
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const height = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    this.setCanvasSize(width, height);
  }

  private setCanvasSize(width: number, height: number): void {
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
    }
    this.camera = { ...this.camera, size: [width, height] };
    this.placeOrbit();
    this.changed();
  }

  // A size of the viewer's own (tests, benchmarks, the README's screenshot), or null to follow
  // the window again.
  fixSize(size: [number, number] | null): void {
    this.fixedSize = size;
    if (size) {
      this.canvas.style.width = `${size[0] / (window.devicePixelRatio || 1)}px`;
      this.canvas.style.height = `${size[1] / (window.devicePixelRatio || 1)}px`;
      this.setCanvasSize(size[0], size[1]);
    } else {
      this.canvas.style.width = this.canvas.style.height = "";
      this.resize();
    }
  }

  changed(): void {
    this.dirty = true;
    for (const listener of this.listeners) listener();
  }

  onChange(listener: () => void): void {
    this.listeners.push(listener);
  }

  setStyleField(name: string, value: Value): void {
    const f = schema.style.find((x) => x.name === name);
    if (!f) throw new Error(`unknown style parameter '${name}'`);
    const checked = checkValue(f, value);
    const next = { ...this.style, [name]: checked };
    if (name === "gamma") next.lighting = "gamma"; // a lone gamma selects its model (Style.replace)
    this.style = next;
    this.preset = "(custom)";
    this.changed();
  }

  setStyle(style: Style, preset = "(custom)"): void {
    this.style = { ...style };
    this.preset = preset;
    this.changed();
    this.refreshPanel();
  }

  applyPreset(name: string): void {
    const preset = schema.presets[name];
    if (!preset) throw new Error(`unknown preset ${name}`);
    this.setStyle({ ...defaults(schema.style), ...preset.style }, name);
  }

  setCameraField(name: string, value: Value): void {
    const f = schema.camera.find((x) => x.name === name);
    if (!f) throw new Error(`unknown camera parameter '${name}'`);
    if (name === "size") throw new Error("the view's size follows the window; give export sizes to Export");
    this.camera = { ...this.camera, [name]: checkValue(f, value) } as CameraParams;
    this.placeOrbit();
    this.changed();
  }

  setVolumeField(name: string, value: Value): void {
    const f = schema.volume.find((x) => x.name === name);
    if (!f) throw new Error(`unknown volume parameter '${name}'`);
    let checked: unknown;
    if (f.kind === "span") checked = value === null ? null : parseSpan(String(value), f.flag, false);
    else if (f.kind === "list") {
      const items = Array.isArray(value) ? value.map(String) : String(value ?? "").split(/[\s,]+/).filter(Boolean);
      parseRanges(items.join(" "));
      checked = items;
    } else checked = checkValue(f, value);
    const next = { ...this.volume, [name]: checked } as VolumeState;
    this.volumeOptions(next); // throws for ranges that cannot be used
    this.volume = next;
    this.scenePassKey = "";
    this.changed();
  }

  private volumeOptions(state = this.volume): VolumeOptions {
    return { ...state, ranges: parseRanges(state.ranges.join(" ")) };
  }

  // -- the view: OrbitControls moves a camera; the Camera fields are read off it ------------

  private get radius(): number {
    const scene = this.scene;
    if (!scene) return 1;
    return scene.data.kind === "mesh" ? scene.data.radius : this.volumeFrame().radius;
  }

  private placeOrbit(): void {
    const distance = fitDistance(this.camera, this.radius) / this.camera.zoom;
    const direction = viewDirection(this.camera.view);
    this.syncingOrbit = true;
    this.orbit.target.set(...this.pan);
    this.orbitCamera.position.set(...(direction.map((v, i) => this.pan[i] + v * distance) as Vec3));
    this.orbitCamera.up.set(0, 1, 0);
    this.orbitCamera.fov = this.camera.fov;
    this.orbitCamera.aspect = this.size[0] / this.size[1];
    this.orbitCamera.near = distance * 1e-3;
    this.orbitCamera.far = distance * 1e3;
    this.orbitCamera.updateProjectionMatrix();
    const fit = fitDistance(this.camera, this.radius);
    this.orbit.minDistance = fit / 1000;
    this.orbit.maxDistance = fit / 0.01;
    this.orbit.update();
    this.syncingOrbit = false;
  }

  private readOrbit(): void {
    if (this.syncingOrbit) return;
    const target = this.orbit.target;
    const offset = this.orbitCamera.position.clone().sub(target);
    const distance = offset.length();
    const azimuth = (Math.atan2(offset.x, offset.z) * 180) / Math.PI;
    const elevation = (Math.asin(Math.max(-1, Math.min(1, offset.y / distance))) * 180) / Math.PI;
    const zoom = fitDistance(this.camera, this.radius) / distance;
    this.camera = { ...this.camera, view: [azimuth, elevation], zoom };
    this.pan = [target.x, target.y, target.z];
    this.changed();
  }

  resetView(): void {
    this.pan = [0, 0, 0];
    this.camera = { ...this.camera, view: [0, 0], zoom: 1 };
    this.placeOrbit();
    this.changed();
  }

  // The view as `stipple render` flags; a panned view has none, so it is said so.
  cameraFlags(): string {
    const c = this.camera;
    const defaultsCamera = defaults(schema.camera) as unknown as CameraParams;
    const flags = [`--view ${fmt(c.view[0], 2)},${fmt(c.view[1], 2)}`, `--zoom ${fmt(c.zoom)}`];
    if (c.up !== (this.scene?.data.kind === "volume" ? "z" : defaultsCamera.up)) flags.push(`--up ${c.up}`);
    if (c.fov !== defaultsCamera.fov) flags.push(`--fov ${fmt(c.fov)}`);
    if (c.projection !== defaultsCamera.projection) flags.push(`--projection ${c.projection}`);
    flags.push(`--size ${c.size[0]}x${c.size[1]}`);
    return flags.join(" ");
  }

  get panned(): boolean {
    return this.pan.some((v) => Math.abs(v) > 1e-9);
  }

  // -- the model ------------------------------------------------------------------------

  setScene(data: SceneData): void {
    const old = this.scene;
    const scene: LoadedScene = { data };
    if (data.kind === "mesh") {
      scene.smooth = meshBuffers(data);
      const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
      for (let i = 0; i < data.positions.length; i++) {
        lo[i % 3] = Math.min(lo[i % 3], data.positions[i]);
        hi[i % 3] = Math.max(hi[i % 3], data.positions[i]);
      }
      scene.bounds = [lo, hi];
    } else {
      scene.field = new VolumeField(data);
    }
    this.scene = scene;
    this.disposeScenePass();
    old?.smooth?.geometry.dispose();
    old?.flat?.geometry.dispose();
    // scans are drawn in their LPS frame, z up, as `stipple volume` draws them
    const up = data.kind === "volume" ? "z" : "y";
    this.camera = { ...this.camera, up };
    this.resetView();
    this.volumeFolder?.folder.show(data.kind === "volume");
    this.refreshPanel();
    this.setMessage("");
  }

  async loadBuffer(name: string, buffer: ArrayBuffer): Promise<void> {
    const suffix = suffixOf(name);
    try {
      if (suffix === ".toml" || suffix === ".json") {
        this.setStyle(parseStyleFile(new TextDecoder().decode(buffer), name));
        this.setMessage("");
        return;
      }
      this.setScene(await loadFile(name, buffer));
    } catch (error) {
      this.setMessage(error instanceof InputError ? error.message
        : `error: ${(error as Error).message ?? error}`);
      throw error;
    } finally {
      this.filesOpened++;
    }
  }

  setMessage(text: string): void {
    this.message = text.replace(/^error: /, "");
    for (const listener of this.listeners) listener();
  }

  private volumeFrame() {
    const scene = this.scene!;
    const key = JSON.stringify(this.volume);
    if (scene.volumeFrame?.key !== key) {
      scene.volumeFrame = { key, value: volumeFrameOf(scene.field!, this.volumeOptions()) };
    }
    return scene.volumeFrame.value;
  }

  private disposeScenePass(): void {
    this.pipeline?.dispose(this.renderer);
    this.pipeline = null;
    this.pipelineKey = "";
    this.scenePass?.dispose();
    this.scenePass = null;
    this.scenePassKey = "";
  }

  // The scene pass for the current model and style, made again only when what it compiles or
  // uploads changes.
  private ensureScenePass(): { pass: ScenePass; centre: number[]; radius: number; bounds: [number[], number[]] } {
    const scene = this.scene!;
    const data = scene.data;
    const key = JSON.stringify([this.style, data.kind === "volume" ? this.volume : null]);
    if (data.kind === "mesh") {
      if (key !== this.scenePassKey) {
        this.scenePass?.dispose();
        const buffers = this.style.flat ? (scene.flat ??= meshBuffers(flatMesh(data))) : scene.smooth!;
        this.scenePass = new SurfacePass(buffers.geometry, this.style, buffers.order,
                                         data.encloses ? { centre: data.centre, radius: data.radius } : null);
        this.scenePassKey = key;
      }
      return { pass: this.scenePass!, centre: data.centre, radius: data.radius, bounds: scene.bounds! };
    }
    const field = scene.field!;
    const { mapping, box, centre, radius } = this.volumeFrame();
    if (key !== this.scenePassKey) {
      scene.bounds = undefined;
      this.scenePass?.dispose();
      const options = this.volumeOptions();
      if (options.composite && options.mode === "dvr" && roundDots(this.style)) {
        // volume/renderer.py VolumeRenderer
        throw new StyleError("--composite stipples every sample with the texel test: give "
          + "--dots texel with it (round dots draw one dot layer)");
      }
      this.warnings = mapping.warnings;
      this.scenePass = new VolumePass(field, this.style, {
        occupancy: occupancy(field, mapping), box, mode: options.mode, composite: options.composite,
        smoothed: options.smooth > 0 ? field.smoothed(options.smooth) : null,
        ranges: texelRanges(mapping, field), ramp: texelRamp(mapping, field),
        opacity: options.opacity, step: options.step,
      });
      this.scenePassKey = key;
    }
    if (!scene.bounds) { // the object-space box around the proxy box: post passes' scissor
      const corners = [0, 1, 2, 3, 4, 5, 6, 7].map((o) => [0, 1, 2].map((a) => box[(o >> a) & 1][a]));
      const points = corners.map((c) => {
        const m = field.data.texToObject;
        return [0, 1, 2].map((r) => m[r * 4] * c[0] + m[r * 4 + 1] * c[1] + m[r * 4 + 2] * c[2] + m[r * 4 + 3]);
      });
      scene.bounds = [[0, 1, 2].map((a) => Math.min(...points.map((p) => p[a]))),
                      [0, 1, 2].map((a) => Math.max(...points.map((p) => p[a])))];
    }
    return { pass: this.scenePass!, centre, radius, bounds: scene.bounds };
  }

  // -- drawing --------------------------------------------------------------------------

  // What the style's dots are drawn with, fetched from Python's data: the noise of texel dots,
  // or the point set and the tone calibration for round dots of ``dotPixels``.
  private async ensureNoise(): Promise<NoiseTextures> {
    const kind = this.style.noise as string;
    const res = this.style.noise_res as number, seed = this.style.seed as number;
    if (!this.noise || this.noise.kind !== kind || this.noise.res !== res || this.noise.seed !== seed) {
      this.noise = await noiseTextures(kind, res, seed, this.served);
    }
    setNoiseFilter(this.noise, this.style.noise_filter === "linear");
    return this.noise;
  }

  private async dotTextures(dotPixels: number): Promise<DotTextures> {
    const kind = this.style.noise as string, seed = this.style.seed as number;
    const [points, density] = await Promise.all([pointTexture(kind, seed, this.served),
                                                 densityTexture(kind, seed, dotPixels, this.served)]);
    return { points, density };
  }

  // Everything one frame needs, made or reused: the scene pass, the pipeline, the framing.
  private async prepare(size: [number, number]): Promise<{ pipeline: Pipeline; inputs: FrameInputs }> {
    if (!this.scene) throw new Error("no model loaded");
    const { pass, centre, radius, bounds } = this.ensureScenePass();
    const camera = { ...this.camera, size };
    const framing = frame(camera, centre, radius, this.pan);
    const key = JSON.stringify([this.scenePassKey, size, this.dpi]);
    let pipeline = this.pipeline;
    if (size[0] !== this.size[0] || size[1] !== this.size[1]) { // an export: its own size
      pipeline = new Pipeline(pass, this.style, size, this.dpi, bounds);
    } else if (!pipeline || key !== this.pipelineKey) {
      this.pipeline?.dispose(this.renderer);
      this.pipeline = null;
      pipeline = new Pipeline(pass, this.style, size, this.dpi, bounds);
      this.pipeline = pipeline;
      this.pipelineKey = key;
    }
    const round = pipeline.roundDots;
    const inputs: FrameInputs = {
      framing, centre, radius, zoom: camera.zoom,
      reference: frame({ ...camera, zoom: 1 }, centre, radius),
      noise: round ? null : await this.ensureNoise(),
      dots: round ? await this.dotTextures(Pipeline.roundDotPixels(this.style, this.dpi, camera.zoom))
        : null,
    };
    return { pipeline, inputs };
  }

  // Draw the view now and show it; resolves when the frame is on the canvas.
  async draw(): Promise<void> {
    this.dirty = false;
    const { pipeline, inputs } = await this.prepare(this.size);
    this.timer.begin();
    pipeline.draw(this.renderer, inputs);
    pipeline.present(this.renderer);
    this.timer.end();
    this.drawn++;
    if (this.drawFailed) { // what stopped the last frame (noise not at hand, msaa) is gone
      this.drawFailed = false;
      this.setMessage("");
    }
    for (const listener of this.listeners) listener();
  }

  // Each pass of ``frames`` frames of the view timed on its own, each waited for by a
  // one-pixel read of the target it drew last (llvmpipe draws a target when it is read, and
  // first whatever that target's drawing reads; finish() alone does not wait for it): pass
  // name -> wall-clock milliseconds, frame by frame, in the order the frame runs them
  // (render.py Renderer.passes; the benchmark reports them).
  async passTimes(frames: number): Promise<Record<string, number[]>> {
    const { pipeline, inputs } = await this.prepare(this.size);
    const gl = this.gl;
    const bytes = new Uint8Array(4), words = new Uint32Array(4);
    const wait = () => {
      const target = this.renderer.getRenderTarget();
      if (target && target.texture.format === THREE.RGBAIntegerFormat) {
        gl.readPixels(0, 0, 1, 1, gl.RGBA_INTEGER, gl.UNSIGNED_INT, words);
      } else {
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, bytes);
      }
    };
    const times: Record<string, number[]> = {};
    for (let frame = 0; frame < frames; frame++) {
      wait();
      for (const [name, run] of pipeline.passes(this.renderer, inputs)) {
        const start = performance.now();
        run();
        wait();
        (times[name] ??= []).push(performance.now() - start);
      }
    }
    this.dirty = true;
    return times;
  }

  get framesDrawn(): number {
    return this.drawn;
  }

  // The render loop: a frame only when something changed (and the timer's results).
  start(): void {
    const loop = () => {
      this.timer.poll();
      if (this.dirty && this.scene && !this.drawing) {
        this.drawing = true;
        this.draw().finally(() => { this.drawing = false; }).catch((error) => {
          this.drawFailed = true;
          this.setMessage(String(error?.message ?? error));
        });
      }
      if (this.timer.waiting) for (const listener of this.listeners) listener();
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // The picture at the view's size or at a larger one, drawn off screen at that size.
  async capture(size: [number, number] = this.size) {
    const { pipeline, inputs } = await this.prepare(size);
    pipeline.draw(this.renderer, inputs);
    const picture = pipeline.read(this.renderer);
    if (pipeline !== this.pipeline) pipeline.dispose(this.renderer);
    this.dirty = true; // the canvas is drawn again from the view's own pipeline
    return picture;
  }

  async exportPng(size: [number, number] = this.size): Promise<Blob> {
    const limit = this.gl.getParameter(this.gl.MAX_RENDERBUFFER_SIZE) as number;
    const factor = Pipeline.supersampling(this.style);
    if (Math.max(...size) * factor > limit) {
      throw new Error(`${size[0]}x${size[1]} needs a buffer beyond the browser's ${limit} pixels a side`);
    }
    const picture = await this.capture(size);
    return encodePng(picture.width, picture.height, picture.rgba, this.style.transparent as boolean);
  }

  // -- the panel ------------------------------------------------------------------------

  buildPanel(container?: HTMLElement): GUI {
    const gui = new GUI({ title: "stipple", container, width: 300 });
    this.gui = gui;
    const report = (error: unknown) => this.setMessage(String((error as Error)?.message ?? error));
    const actions = {
      open: () => (document.getElementById("file-input") as HTMLInputElement).click(),
      savePng: () => this.exportPng().then((b) => download(b, "stipple.png"), report),
      exportSize: `${this.size[0] * 2}x${this.size[1] * 2}`,
      saveLargePng: () => {
        const match = /^(\d+)x(\d+)$/.exec(actions.exportSize.trim());
        if (!match) return report(new Error("export size must be WIDTHxHEIGHT"));
        this.exportPng([Number(match[1]), Number(match[2])]).then((b) => download(b, "stipple.png"), report);
      },
      saveToml: () => download(new Blob([styleToToml(this.style)], { type: "application/toml" }), "style.toml"),
      saveJson: () => download(new Blob([styleToJson(this.style)], { type: "application/json" }), "style.json"),
      copyFlags: () => {
        const text = this.cameraFlags();
        navigator.clipboard?.writeText(text).catch(() => undefined);
        this.notice = `${text}${this.panned ? "  (the pan has no flag: double-click the view to reset it)" : ""}`;
        for (const listener of this.listeners) listener();
      },
      reset: () => this.resetView(),
      preset: this.preset,
      dpi: 0,
    };
    const files = gui.addFolder("file");
    files.add(actions, "open").name("open mesh, volume or style…");
    files.add(actions, "saveToml").name("save style (TOML)");
    files.add(actions, "saveJson").name("save style (JSON)");
    files.add(actions, "savePng").name("save PNG (view size)");
    files.add(actions, "exportSize").name("export size");
    files.add(actions, "saveLargePng").name("save PNG at export size");
    files.add(actions, "copyFlags").name("copy camera as flags");
    files.add(actions, "reset").name("reset view");
    files.add(actions, "dpi", 0, 2400, 1).name("dpi (mm lengths)").onFinishChange((v: number) => {
      this.dpi = v > 0 ? v : null;
      this.changed();
      this.refreshPanel();
    });
    const presetController = gui.add(actions, "preset", ["(custom)", ...Object.keys(schema.presets)])
      .name("preset").onChange((name: string) => {
        if (name !== "(custom)") this.applyPreset(name);
      });
    this.onChange(() => { if (actions.preset !== this.preset) { actions.preset = this.preset; presetController.updateDisplay(); } });
    const aaChoices = schema.style.find((f) => f.name === "aa")!.choices!.filter((c) => !c.startsWith("msaa"));
    const px = (name: string, value: Value) => {
      try { return lengthToPixels(value, this.dpi, name); } catch { return NaN; }
    };
    this.folders = [
      new GeneratedFolder(gui, "style", schema.style, {
        get: (name) => this.style[name], set: (name, value) => this.setStyleField(name, value), px,
      }, report, { choices: { aa: aaChoices } }),
      new GeneratedFolder(gui, "camera", schema.camera, {
        get: (name) => (this.camera as any)[name], set: (name, value) => this.setCameraField(name, value),
      }, report, { skip: ["size"] }),
    ];
    this.volumeFolder = new GeneratedFolder(gui, "volume", schema.volume, {
      get: (name) => (this.volume as any)[name], set: (name, value) => this.setVolumeField(name, value),
    }, report);
    this.folders.push(this.volumeFolder);
    this.volumeFolder.folder.show(this.scene?.data.kind === "volume");
    this.folders[1].folder.close();
    // the camera's fields follow the orbit
    this.onChange(() => this.folders[1]?.refresh());
    return gui;
  }

  refreshPanel(): void {
    for (const folder of this.folders) folder.refresh();
  }
}

export async function fetchScene(url: string): Promise<SceneData> {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: ${response.status}`);
  return decodeScene(await response.arrayBuffer());
}
