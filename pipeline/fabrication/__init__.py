"""Fabrication: from the built design to the printer.

- :mod:`~pipeline.fabrication.printability`: per printed part, whether it fits the bed of
  printed.yaml's ``printer:`` (a 90° turn about z allowed), the overhang area that needs
  support, the thin walls, and the filament (mass, length) and a rough print time;
- :mod:`~pipeline.fabrication.threemf`: slicer-ready 3MF files, one per print profile
  (``print/<profile>.3mf``), every copy laid out on the bed and carrying the profile's
  settings for PrusaSlicer and OrcaSlicer.

Everything here reads a :class:`pipeline.design.build.Design` (each part's STL in mm, part
frame, z = print direction, bed at z = 0) and writes nothing.
"""
