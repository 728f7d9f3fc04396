# Tolerances of the BOM-level inputs: how far the robot as printed, bought and assembled can
# be from the design in bom/. `pdw robust` samples them (quasi-random, seeded) and classifies
# each sampled robot as a stability-map cell is (pipeline/stability/robust.py).
#
# Every entry is one distribution:
#   distribution: normal   with sigma_<unit>       (standard deviation; truncated at
#                                                   +-truncate_sigma, default 3, and at the
#                                                   physical limit, e.g. a mass stays > 0)
#   distribution: uniform  with half_width_<unit>  (uniform over +-half_width)
# Units: _pct = per cent of the design value; _g, _mm, _deg, _rad absolute.
#   correlation: batch  every copy of a BOM line takes the same draw (one order, one bar,
#                       one spool, one G-code: the error is shared)
#   correlation: unit   every copy its own draw (copies weighed or set one by one)
#   source: where the number comes from (required; written to generated/robust.json).
# `defaults` apply to every line of their kind; `parts`, `materials`, `positions` and
# `segments` override single lines (any key left out comes from the default; `source` is
# required: say why this line differs).
#
# What is sampled: every bought part's mass (by mass_source); every printed part's walls
# (perimeters and skins) and infill separately, and one filament factor per material (the
# spool's diameter moves every part printed from it); the coordinate of every adjustable
# placement along its direction (assembly.yaml); each leg segment's length, each foot's
# radius and angle; the knee stops' stiffness, damping and hyperextension. Printed dimensions
# and shaft cut lengths enter through the segment lengths, the feet and the knee-stop angle
# (their effect on mass is inside the mass figures). Non-adjustable positions are set by
# printed bores and seats (printer tolerance, a fraction of a mm): not sampled.

defaults:
  mass:
    measured:
      distribution: uniform
      half_width_g: 1.0
      correlation: unit
      source: >-
        Assumed scale (our assumption, nothing is weighed yet): a kitchen scale with 1 g
        resolution and +-1 g accuracy, the usual specification of 5 kg / 1 g kitchen scales;
        uniform over +-1 g, each unit weighed on its own. With a 0.1 g scale write 0.1.
    catalogue:
      distribution: uniform
      half_width_pct: 5.0
      correlation: batch
      source: >-
        Catalogue masses are nominal figures rounded to two digits (e.g. 2.1 g for a
        604-2Z) and differ by a few per cent between makers of the same size: +-5 %,
        uniform; one order from one maker (batch).
    estimate:
      distribution: normal
      sigma_pct: 7.5
      correlation: batch
      source: >-
        Density x primitive volume or a typical listed value: the primitive leaves out
        chamfers, threads, set screws, flanges and coatings, and a listed value may be for
        another make. Such estimates are within about +-15 % (2 sigma): sigma 7.5 %. The
        error is in the estimate, so every copy shares it (batch).
  printed:
    filament:
      distribution: uniform
      half_width_pct: 3.4
      source: >-
        Filament diameter tolerance +-0.02 to +-0.05 mm on 1.75 mm (Prusament +-0.02 mm,
        generic brands +-0.03 to +-0.05 mm, manufacturers' datasheets). The slicer meters
        filament by length, so the mass flow goes with the diameter squared: +-2.3 to
        +-5.7 %. The middle, +-0.03 mm, gives +-3.4 %, uniform; one spool per material moves
        every part printed from it.
    walls:
      distribution: normal
      sigma_pct: 3.0
      correlation: batch
      source: >-
        Perimeters and skins as extruded against the model (perimeters x line width, skins
        at full density, pipeline/design/massprops.py): the extrusion multiplier is
        calibrated to about +-5 % and line overlap is not modelled; sigma 3 % (our
        estimate). Every copy comes from the same G-code (batch).
    infill:
      distribution: normal
      sigma_pct: 10.0
      correlation: batch
      source: >-
        The infill region at the nominal fraction: the pattern overlaps at its crossings
        and with the perimeters (infill/perimeter overlap of 10-25 % of a line width in
        common slicers) and is cut short in thin sections, so the printed fraction is
        within about +-20 % of the nominal (2 sigma): sigma 10 % (our estimate). Parts
        printed solid (100 % infill) take the walls figure for their whole volume.
    weighed:
      distribution: uniform
      half_width_g: 1.0
      correlation: unit
      source: >-
        A printed part with weighed_mass_g: the scale's figure (the assumed 1 g kitchen
        scale, as mass.measured), each copy weighed on its own.
  position:
    distribution: normal
    sigma_mm: 0.5
    correlation: unit
    source: >-
      An adjustable collar, weight or board set by hand against a calliper: within about
      +-0.5 to +-1 mm; sigma 0.5 mm (95 % within +-1 mm). Each copy is set on its own.
  segment:
    length:
      distribution: normal
      sigma_mm: 0.2
      source: >-
        Joint axis to joint axis: the shaft cut (precision shafts cut to length, +-0.1 mm
        catalogue tolerance), the bore depths and bearing seats of the two printed joint
        pieces (printer Z/XY tolerance +-0.15 mm each) and seating the shaft in its bores
        by hand (+-0.2 mm); as uniform errors their root sum square is 0.18 mm: sigma
        0.2 mm, for the pair's mean length.
    foot_radius:
      distribution: normal
      sigma_mm: 0.15
      source: >-
        The printed foot arc (printer XY tolerance +-0.15 mm, sigma 0.09 mm) and the TPU
        sole's thickness (+-one 0.2 mm layer, sigma 0.12 mm): sigma 0.15 mm.
    foot_eps:
      distribution: normal
      sigma_deg: 0.3
      source: >-
        The foot's angle on the shank is set by its 12 mm shaft bore: +-0.1 mm (printer XY)
        at either end of the bore tilts it by up to +-0.7 deg, sigma 0.4 deg; the hub
        clamps the shaft in the bore's middle, so sigma 0.3 deg.
  knee_stop:
    stiffness:
      distribution: normal
      sigma_pct: 15.0
      source: >-
        The TPU 95A pads: hardness scatters by +-2 to +-3 Shore A between batches
        (filament datasheets), and near 95A the modulus rises steeply with hardness; the
        pad is printed at 30 % infill, whose stiffness follows the printed fraction (see
        printed.infill). sigma 15 % (our estimate; +-30 % at 2 sigma). All four pads come
        from one spool and one print.
    damping:
      distribution: normal
      sigma_pct: 20.0
      source: >-
        TPU's loss factor varies with the batch, the temperature and the strain rate more
        than its modulus: sigma 20 % (our estimate).
    hyperextension:
      distribution: normal
      sigma_deg: 0.2
      source: >-
        The stop angle is set by the printed stop face and the pad's thickness: +-0.1 mm
        (printer tolerance) on the pad's 16 mm lever from the knee axis (assembly.yaml) is
        +-0.36 deg; sigma 0.2 deg.

parts:
  shaft_4x50:
    mass: &precision_shaft
      distribution: normal
      sigma_pct: 1.0
      source: >-
        A precision ground shaft is the primitive: diameter h6 (0/-8 um, at most -0.4 % in
        mass on the 4 mm shafts), length +-0.1 mm; the stainless density lies within
        7.75-8.0 g/cm3 (AISI 420 to 304) around the 7.93 used: +-1.6 %. sigma 1 %, one
        order (batch).
  shaft_4x100:
    mass: *precision_shaft
  shaft_6x200:
    mass: *precision_shaft
  shaft_6x300:
    mass: *precision_shaft
  hip_weight:
    mass:
      distribution: normal
      sigma_pct: 2.0
      source: >-
        A steel disc 100/12 x 13.1 mm made to drawing: diameters and thickness within
        +-0.1 mm (+-0.8 % on the thickness) and the steel density within 7.80-7.87 g/cm3:
        sigma 2 % also covers a disc cut from plate and faced to thickness. Weigh it once
        made and write its mass as measured.
