// Frame times: GPU time from EXT_disjoint_timer_query_webgl2 where the browser offers it,
// otherwise the wall clock around the frame up to a one-pixel read that waits for the GPU.
export class FrameTimer {
  readonly kind: "gpu timer query" | "wall clock";
  private readonly ext: any;
  private pending: WebGLQuery[] = [];
  private query: WebGLQuery | null = null;
  private started = 0;
  private readonly recent: number[] = [];

  constructor(private readonly gl: WebGL2RenderingContext) {
    this.ext = gl.getExtension("EXT_disjoint_timer_query_webgl2");
    this.kind = this.ext ? "gpu timer query" : "wall clock";
  }

  begin(): void {
    this.started = performance.now();
    if (this.ext && !this.query) {
      this.query = this.gl.createQuery();
      this.gl.beginQuery(this.ext.TIME_ELAPSED_EXT, this.query!);
    }
  }

  end(): void {
    if (this.ext && this.query) {
      this.gl.endQuery(this.ext.TIME_ELAPSED_EXT);
      this.pending.push(this.query);
      this.query = null;
    } else {
      const pixel = new Uint8Array(4);
      this.gl.readPixels(0, 0, 1, 1, this.gl.RGBA, this.gl.UNSIGNED_BYTE, pixel);
      this.push(performance.now() - this.started);
    }
  }

  // collect finished queries; a disjoint event (the GPU was interrupted) throws them away
  poll(): void {
    if (!this.ext) return;
    const gl = this.gl;
    const disjoint = gl.getParameter(this.ext.GPU_DISJOINT_EXT);
    while (this.pending.length) {
      const query = this.pending[0];
      if (!gl.getQueryParameter(query, gl.QUERY_RESULT_AVAILABLE)) break;
      const nanoseconds = gl.getQueryParameter(query, gl.QUERY_RESULT);
      if (!disjoint) this.push(nanoseconds / 1e6);
      gl.deleteQuery(query);
      this.pending.shift();
    }
  }

  private push(ms: number): void {
    this.recent.push(ms);
    if (this.recent.length > 30) this.recent.shift();
  }

  get waiting(): boolean { return this.pending.length > 0; }

  // forget the frames so far (a new style: its frames are timed on their own)
  reset(): void {
    this.recent.length = 0;
  }

  get count(): number { return this.recent.length; }

  // median of the recent frames, in milliseconds
  median(): number | null {
    if (!this.recent.length) return null;
    const sorted = [...this.recent].sort((a, b) => a - b);
    return sorted[Math.floor(sorted.length / 2)];
  }
}
