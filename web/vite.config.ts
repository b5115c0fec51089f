// The viewer is built into the Python package, so `pip install` users need no Node:
// `stipple view` serves src/stipple/viewer/static. Relative URLs let the same files work from
// any static host (no server of stipple's own), starting on the built-in bunny.
import { defineConfig } from "vite";

export default defineConfig({
  base: "./",
  build: {
    outDir: "../src/stipple/viewer/static",
    emptyOutDir: true,
    assetsDir: "assets",
    chunkSizeWarningLimit: 2000,
    target: "es2022",
  },
});
