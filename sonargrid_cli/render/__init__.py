"""Figures: maps and models drawn as the paper draws them (red occupied, blue empty).

The modules are imported by name (``render.maps``, ``render.figure``, ``render.thumbnails``):
a sweep's workers keep thumbnails and need no matplotlib, which takes about a second to import.
"""
