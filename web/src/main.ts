// Start the viewer: the model `stipple view` preloaded (or the built-in bunny on a static
// page), the panel, files by drag and drop, the frame-time readout, and window.stipple, the
// hooks the browser tests and the benchmark drive it through.
import "./style.css";
import { fetchScene, Viewer } from "./app";
import { shaderSource } from "./shaders";
import { schema, styleToToml } from "./schema";
import { Pipeline } from "./renderer";
import { densityTable } from "./pointset";

async function serverConfig(): Promise<{ server: boolean; scene: string | null; name: string | null }> {
  try {
    const response = await fetch("api/config.json", { cache: "no-store" });
    if (response.ok) return await response.json();
  } catch { /* a static page: no server of stipple's own */ }
  return { server: false, scene: null, name: null };
}

function toBase64(bytes: Uint8Array): string {
  let text = "";
  for (let i = 0; i < bytes.length; i += 0x8000) {
    text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  }
  return btoa(text);
}

async function main(): Promise<void> {
  const canvas = document.getElementById("view") as HTMLCanvasElement;
  const status = document.getElementById("status")!;
  const message = document.getElementById("message")!;
  const readout = document.getElementById("readout")!;
  const notice = document.getElementById("notice")!;
  const viewer = new Viewer(canvas);
  const config = await serverConfig();
  viewer.served = config.server;
  viewer.buildPanel();

  const update = () => {
    const scene = viewer.scene?.data;
    const what = !scene ? "no model"
      : scene.kind === "mesh" ? `${scene.name}: ${(scene.indices.length / 3).toLocaleString("en")} triangles`
        : `${scene.name}: ${scene.dims.join("×")} voxels`;
    status.textContent = `${what} · ${viewer.size[0]}×${viewer.size[1]}`
      + (viewer.warnings.length ? ` · ${viewer.warnings.join("; ")}` : "");
    message.hidden = viewer.message === "";
    message.textContent = viewer.message;
    notice.hidden = viewer.notice === "";
    notice.textContent = viewer.notice;
    const ms = viewer.timer.median();
    readout.textContent = ms === null ? "" : `${ms.toFixed(1)} ms a frame (${viewer.timer.kind})`;
  };
  viewer.onChange(update);

  const openFile = async (file: File) => {
    try {
      await viewer.loadBuffer(file.name, await file.arrayBuffer());
    } catch { /* the message is on the page; the model stays */ }
  };
  const input = document.getElementById("file-input") as HTMLInputElement;
  input.addEventListener("change", () => {
    if (input.files?.[0]) openFile(input.files[0]);
    input.value = "";
  });
  window.addEventListener("dragover", (event) => { event.preventDefault(); document.body.classList.add("dragging"); });
  window.addEventListener("dragleave", () => document.body.classList.remove("dragging"));
  window.addEventListener("drop", (event) => {
    event.preventDefault();
    document.body.classList.remove("dragging");
    const file = event.dataTransfer?.files?.[0];
    if (file) openFile(file);
  });

  try {
    viewer.setScene(await fetchScene(config.scene ?? "data/bunny.stpl"));
  } catch (error) {
    viewer.setMessage(`cannot load the model: ${(error as Error).message}`);
  }
  viewer.start();

  // for the browser tests and the benchmark (tests/test_viewer.py, benchmarks/viewer_frames.py)
  (window as any).stipple = {
    viewer, schema, shaderSource, styleToml: () => styleToToml(viewer.style),
    programSources(): { vertex: string; fragment: string }[] {
      const gl = viewer.gl;
      return (viewer.renderer.info.programs ?? []).map((p: any) => {
        const shaders = gl.getAttachedShaders(p.program) ?? [];
        const source = (type: number) => gl.getShaderSource(
          shaders.find((s) => gl.getShaderParameter(s, gl.SHADER_TYPE) === type)!) ?? "";
        return { vertex: source(gl.VERTEX_SHADER), fragment: source(gl.FRAGMENT_SHADER) };
      });
    },
    async read(size?: [number, number]) {
      const picture = await viewer.capture(size ?? undefined);
      return { width: picture.width, height: picture.height, rgba: toBase64(picture.rgba) };
    },
    async png(size?: [number, number]) {
      const blob = await viewer.exportPng(size ?? undefined);
      return toBase64(new Uint8Array(await blob.arrayBuffer()));
    },
    // ``frames`` frames, each waited for (a one-pixel read): their wall-clock times, and the
    // median of their GPU timer queries where the browser has them
    async timeFrames(frames: number) {
      await viewer.draw();
      viewer.timer.reset();
      const wall: number[] = [];
      for (let i = 0; i < frames; i++) {
        viewer.changed();
        const start = performance.now();
        await viewer.draw();
        const pixel = new Uint8Array(4);
        viewer.gl.readPixels(0, 0, 1, 1, viewer.gl.RGBA, viewer.gl.UNSIGNED_BYTE, pixel);
        wall.push(performance.now() - start);
      }
      for (let wait = 0; viewer.timer.waiting && wait < 100; wait++) {
        await new Promise((resolve) => setTimeout(resolve, 10));
        viewer.timer.poll();
      }
      return { wall, gpu: viewer.timer.count ? viewer.timer.median() : null };
    },
    passTimes: (frames: number) => viewer.passTimes(frames),
    supersampling: () => Pipeline.supersampling(viewer.style),
    // the tone calibration the page uploads for round dots of ``dotPixels`` (G-buffer pixels)
    async densityTable(kind: string, seed: number, dotPixels: number) {
      const table = await densityTable(kind, seed, dotPixels, viewer.served);
      return { values: Array.from(table.values), shape: table.shape };
    },
  };
  document.body.dataset.ready = "true";
  update();
}

main().catch((error) => {
  const message = document.getElementById("message")!;
  message.hidden = false;
  message.textContent = `the viewer cannot start: ${(error as Error).message ?? error}`;
  console.error(error);
});
