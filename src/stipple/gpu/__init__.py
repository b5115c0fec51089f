"""OpenGL plumbing: the headless context and the shader program loader."""
