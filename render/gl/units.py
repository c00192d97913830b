"""Texture units, fixed for every program, so passes never fight over a binding.

The pack's textures take units 0..8 (at most eight RGB textures, 24 tones, or
the threshold map on unit 0); the rest are one texture each.
"""

TAM_UNIT0 = 0
BASE_COLOR_UNIT = 9
RAMP_UNIT = 10
DEPTH_UNIT = 11
