// The picture as a PNG file of the kind image.py writes: 8-bit grey, or grey and alpha for
// transparent styles (a canvas would only give RGBA).
import { zlibSync } from "three/examples/jsm/libs/fflate.module.js";

const CRC_TABLE = new Uint32Array(256).map((_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});

function crc32(bytes: Uint8Array): number {
  let c = 0xffffffff;
  for (const b of bytes) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function chunk(type: string, data: Uint8Array): Uint8Array {
  const out = new Uint8Array(12 + data.length);
  const view = new DataView(out.buffer);
  view.setUint32(0, data.length);
  for (let i = 0; i < 4; i++) out[4 + i] = type.charCodeAt(i);
  out.set(data, 8);
  view.setUint32(8 + data.length, crc32(out.subarray(4, 8 + data.length)));
  return out;
}

// ``rgba``: rows top to bottom, paper brightness in red, coverage in alpha
export function encodePng(width: number, height: number, rgba: Uint8Array,
                          transparent: boolean): Blob {
  const channels = transparent ? 2 : 1;
  const rows = new Uint8Array(height * (1 + width * channels));
  for (let y = 0; y < height; y++) {
    let at = y * (1 + width * channels) + 1; // filter byte 0: none
    for (let x = 0; x < width; x++) {
      const i = (y * width + x) * 4;
      rows[at++] = rgba[i];
      if (transparent) rows[at++] = rgba[i + 3];
    }
  }
  const header = new Uint8Array(13);
  const view = new DataView(header.buffer);
  view.setUint32(0, width);
  view.setUint32(4, height);
  header[8] = 8;                        // bit depth
  header[9] = transparent ? 4 : 0;      // grey and alpha, or grey
  const signature = new Uint8Array([137, 80, 78, 71, 13, 10, 26, 10]);
  const parts = [signature, chunk("IHDR", header), chunk("IDAT", zlibSync(rows, { level: 6 })),
                 chunk("IEND", new Uint8Array(0))];
  return new Blob(parts as BlobPart[], { type: "image/png" });
}

export function download(blob: Blob, name: string): void {
  const url = URL.createObjectURL(blob);
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.appendChild(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
