"""Render passes, one per file. Each says what it reads and writes, owns its uniforms, and has
one ``render`` method; ``stipple.render`` chains them."""
