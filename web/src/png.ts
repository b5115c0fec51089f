// The picture as a PNG file: grey, or grey and alpha for transparent styles (image.py writes
// the same two kinds).
export async function encodePng(width: number, height: number, rgba: Uint8Array,
                                transparent: boolean): Promise<Blob> {
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = height;
  const context = canvas.getContext("2d")!;
  const image = context.createImageData(width, height);
  for (let i = 0; i < width * height; i++) {
    const grey = rgba[i * 4];
    image.data[i * 4] = image.data[i * 4 + 1] = image.data[i * 4 + 2] = grey;
    image.data[i * 4 + 3] = transparent ? rgba[i * 4 + 3] : 255;
  }
  context.putImageData(image, 0, 0);
  return new Promise((resolve, reject) => canvas.toBlob(
    (blob) => (blob ? resolve(blob) : reject(new Error("the browser could not encode the PNG"))),
    "image/png"));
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
