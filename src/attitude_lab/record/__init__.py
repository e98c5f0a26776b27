"""Recording layer: the only part of attitude_lab (besides ``sim``) that imports rerun.

Converts quaternions to rerun's (x, y, z, w) order here and nowhere else. This ``__init__``
imports nothing heavy.
"""
