// The vertex stage of every full-screen pass: one triangle that covers the viewport, made from
// gl_VertexID alone (draw 3 vertices with no buffers). The fragment stage reads its pixel with
// gl_FragCoord. FULLSCREEN_FAR puts it at the far plane, for passes that run only where the
// scene drew something (a depth test against the scene's depth).

#if defined VERTEX_SHADER
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
#if defined FULLSCREEN_FAR
    // just in front of the far plane: a depth test GREATER passes where anything was drawn
    gl_Position = vec4(corner * 2.0 - 1.0, 0.999999, 1.0);
#else
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
#endif
}
#endif
