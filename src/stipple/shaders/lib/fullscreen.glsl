// The vertex stage of every full-screen pass: one triangle that covers the viewport, made from
// gl_VertexID alone (draw 3 vertices with no buffers). The fragment stage reads its pixel with
// gl_FragCoord.

#if defined VERTEX_SHADER
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
#endif
