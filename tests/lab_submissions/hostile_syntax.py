"""Hostile: not even Python."""

def quat_multiply(p, q)
    return p
