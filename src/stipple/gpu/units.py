"""Texture units: one table for every pass, so no two samplers a program uses share a unit.

A program binds each of its samplers to the unit named here; passes that run one after another
may reuse units, but the scene passes (surface, volume) bind noise and their own data at once,
and the post passes read G-buffer targets beside them.
"""

NOISE = 0         # the solid noise (lib/noise.glsl)
NOISE_CDF = 1     # the linear-filter CDF table
VOLUME = 2        # the volume's scalars
BRICKS = 3        # the volume's brick occupancy
SMOOTHED = 4      # the blurred copy normals are taken from
SOURCE = 4        # a resolve's input colour (post passes only: never beside SMOOTHED)
NORMAL = 5        # G-buffer normal and view depth
DEPTH = 6         # G-buffer depth
POINTS = 7        # the round-dot point set
DOT_DENSITY = 8   # the round-dot tone calibration
DOT_RECORDS = 9   # the G-buffer's dot target (post passes)
DOT_TILES = 10    # the round-dot tiles (post passes)
RAY_STATE = 11    # a bricked volume's rays: what they gathered so far (volume pass only)
RAY_GRADIENT = 12
