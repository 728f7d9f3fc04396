# Bought parts (FACTS section 6 / thesis appendix B), quantities for the whole robot.
# Units at this boundary: mass_g per unit in grams, dimensions in mm.
# Nothing has been weighed yet: every mass is an `estimate` (density x simple volume, or a
# typical value) or `catalogue`; `mass_g: from_density` = material density x the volume of
# `geometry` (mass_source must then be estimate). The geometry is the simple solid used for
# the part's inertia (axis = its local z, centred at its origin).
# Change the lumped weights (hip_weight, thigh_mass) here: their mass_g is a tuning knob.
parts:
  # ---------------------------------------------------------------- shafts and tubes
  shaft_4x50:
    description: Precision shaft D4 x L50 mm, stainless steel (outer knee axles)
    quantity: 2
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density 7930 kg/m3 x solid cylinder D4 x 50 mm (= 4.98 g)
    material: stainless_steel
    geometry: {kind: cylinder, diameter_mm: 4, length_mm: 50}
  shaft_4x100:
    description: Precision shaft D4 x L100 mm, stainless steel (inner knee axle, inner-feet link)
    quantity: 2
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density x solid cylinder D4 x 100 mm (= 9.96 g)
    material: stainless_steel
    geometry: {kind: cylinder, diameter_mm: 4, length_mm: 100}
  shaft_6x200:
    description: Precision shaft D6 x L200 mm, stainless steel (thigh shafts, 2 per outer thigh, 4 inner)
    quantity: 8
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density x solid cylinder D6 x 200 mm (= 44.8 g)
    material: stainless_steel
    geometry: {kind: cylinder, diameter_mm: 6, length_mm: 200}
  shaft_6x300:
    description: Precision shaft D6 x L300 mm, stainless steel (hip shaft and the 4 shank shafts)
    quantity: 5
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density x solid cylinder D6 x 300 mm (= 67.3 g)
    material: stainless_steel
    geometry: {kind: cylinder, diameter_mm: 6, length_mm: 300}
  cf_tube_12p7x300:
    description: Roll-wrapped carbon-fibre tube 12.7 (10 ID) x 300 mm, joins the outer thighs
    quantity: 1
    mass_g: from_density
    mass_source: estimate
    source_note: CFRP density 1550 kg/m3 x tube 12.7/10 x 300 mm (= 22.4 g)
    material: carbon_fibre
    geometry: {kind: tube, outer_diameter_mm: 12.7, inner_diameter_mm: 10, length_mm: 300}
  # ---------------------------------------------------------------- collars, hubs, bearings
  collar_4mm:
    description: Shaft collar 4 mm bore, stainless steel (set screw)
    quantity: 10
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density x ring 10/4 x 6 mm (typical 4 mm collar size; = 3.1 g)
    material: stainless_steel
    geometry: {kind: tube, outer_diameter_mm: 10, inner_diameter_mm: 4, length_mm: 6}
  collar_6mm:
    description: Shaft collar 6 mm bore, stainless steel (set screw); the sliding CoM/inertia tuners
    quantity: 24
    mass_g: from_density
    mass_source: estimate
    source_note: stainless density x ring 12/6 x 8 mm (typical 6 mm collar size; = 5.4 g)
    material: stainless_steel
    geometry: {kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 6, length_mm: 8}
  hub_6mm:
    description: >-
      Flanged shaft hub 6 mm bore (4 x M3 on a 16 mm bolt circle), aluminium (the usual
      hobby "universal mounting hub" with this pattern is machined aluminium)
    quantity: 24
    mass_g: from_density
    mass_source: estimate
    source_note: >-
      aluminium density x ring 16/6 x 8 mm (flange D19 x 3 and boss D12 x 5 averaged; = 3.7 g);
      the thesis does not name the hub's material, not weighed
    material: aluminium
    geometry: {kind: tube, outer_diameter_mm: 16, inner_diameter_mm: 6, length_mm: 8}
  bearing_604zz:
    description: Ball bearing 604ZZ, 4 x 12 x 4 mm, shielded (knees, in the knee-joint-thigh pieces)
    quantity: 8
    mass_g: 2.1
    mass_source: catalogue
    source_note: typical catalogue mass of a 604-2Z bearing (~2.1 g); not weighed
    material: steel
    geometry: {kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 4, length_mm: 4}
  bearing_mf126zz:
    description: Flanged ball bearing MF126ZZ, 6 x 12 x 4 mm (hip-joint pieces and hip weights)
    quantity: 12
    mass_g: 1.7
    mass_source: catalogue
    source_note: typical catalogue mass of an MF126ZZ (~1.7 g); not weighed
    material: steel
    geometry: {kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 6, length_mm: 4}
  # ---------------------------------------------------------------- belt drive
  pulley_gt2_16t_4mm:
    description: GT2 timing pulley 16 teeth, 4 mm bore, aluminium, for 6 mm belt
    quantity: 1
    mass_g: 6.0
    mass_source: estimate
    source_note: >-
      aluminium 2700 kg/m3 x ring 14/4 x 14 mm = 5.3 g plus flanges/set screws, rounded to 6 g
    material: aluminium
    geometry: {kind: tube, outer_diameter_mm: 14, inner_diameter_mm: 4, length_mm: 14}
  pulley_gt2_16t_6mm:
    description: GT2 timing pulley 16 teeth, 6 mm bore, aluminium, for 6 mm belt
    quantity: 5
    mass_g: 5.5
    mass_source: estimate
    source_note: aluminium x ring 14/6 x 14 mm = 4.8 g plus flanges/set screws, rounded to 5.5 g
    material: aluminium
    geometry: {kind: tube, outer_diameter_mm: 14, inner_diameter_mm: 6, length_mm: 14}
    spare: 2   # the BOM has 5; our reading places 3 (2 on the hip shaft, 1 on an outer knee)
  idler_gt2_16t_smooth:
    description: GT2 idler 16T-equivalent, smooth, 3 mm bore, aluminium with bearings
    quantity: 8
    mass_g: 3.0
    mass_source: estimate
    source_note: >-
      aluminium body D9.7 (16T pitch circle 10.2) / 6 x 7 mm + two flanges D13 x 1 mm (1.5 g)
      plus two MR63ZZ bearings (~0.5 g each), rounded up to 3 g
    material: aluminium
    geometry: {kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 3, length_mm: 9}
  idler_gt2_16t_toothed:
    description: GT2 idler 16 teeth, toothed, 3 mm bore, aluminium with bearings
    quantity: 4
    mass_g: 3.0
    mass_source: estimate
    source_note: >-
      aluminium body D9.7 (16T pitch circle 10.2) / 6 x 7 mm + two flanges D13 x 1 mm (1.5 g)
      plus two MR63ZZ bearings (~0.5 g each), rounded up to 3 g
    material: aluminium
    geometry: {kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 3, length_mm: 9}
  belt_gt2_600:
    description: GT2 closed-loop timing belt 600 mm x 6 mm (one per outer leg, hip to knee)
    quantity: 2
    mass_g: 4.5
    mass_source: estimate
    source_note: ~7.5 g/m for a 6 mm glass-fibre GT2 belt x 0.6 m
    material: null
    geometry: {kind: box, size_mm: [12, 276, 6]}   # the two strands between hip and knee pulleys
    # as assembled: the loop around the hip and knee pulleys (Ø14, 276 mm apart)
    assembly_shape: {kind: belt_loop, pulley_diameter_mm: 14, centre_distance_mm: 276, thickness_mm: 1.4, width_mm: 6}
  # ---------------------------------------------------------------- fasteners (point masses)
  screw_nylon_m2p5x6:
    description: White nylon screw M2.5 x 6 (foot IMUs; no conduction, no magnetometer interference)
    quantity: 16
    mass_g: 0.05
    mass_source: estimate
    source_note: nylon 1140 kg/m3 x (head D4.5x2 + shank D2.5x6 mm) = 0.05 g
    material: nylon
    geometry: {kind: point}
  screw_nylon_m2p5x10:
    description: White nylon screw M2.5 x 10 (thigh IMUs)
    quantity: 12
    mass_g: 0.07
    mass_source: estimate
    source_note: nylon density x (head D4.5x2 + shank D2.5x10 mm) = 0.07 g
    material: nylon
    geometry: {kind: point}
  nut_nylon_m2p5:
    description: White nylon hex nut M2.5
    quantity: 28
    mass_g: 0.03
    mass_source: estimate
    source_note: nylon density x hex 5 AF x 2 mm less the bore = 0.03 g
    material: nylon
    geometry: {kind: point}
  screw_m3x10:
    description: Bolt M3 x 10, steel (thigh shaft hubs, 4 per hub)
    quantity: 64
    mass_g: 0.95
    mass_source: estimate
    source_note: steel 7850 kg/m3 x (socket head D5.5x3 + shank D3x10 mm) = 0.95 g
    material: steel
    geometry: {kind: point}
  screw_m3x14:
    description: Bolt M3 x 14, steel (CF-tube clamps, 2 per clamp)
    quantity: 8
    mass_g: 1.15
    mass_source: estimate
    source_note: steel density x (head D5.5x3 + shank D3x14 mm) = 1.15 g
    material: steel
    geometry: {kind: point}
  screw_m3x20:
    description: Bolt M3 x 20, steel (shank shaft hubs, 4 per hub)
    quantity: 32
    mass_g: 1.45
    mass_source: estimate
    source_note: steel density x (head D5.5x3 + shank D3x20 mm) = 1.45 g
    material: steel
    geometry: {kind: point}
  screw_m3x25:
    description: Bolt M3 x 25, steel (idler axles)
    quantity: 12
    mass_g: 1.7
    mass_source: estimate
    source_note: steel density x (head D5.5x3 + shank D3x25 mm) = 1.7 g
    material: steel
    geometry: {kind: point}
  nut_m3:
    description: Hex nut M3, steel (one per M3 bolt)
    quantity: 116
    mass_g: 0.38
    mass_source: estimate
    source_note: steel density x hex 5.5 AF x 2.4 mm less the D3 bore = 0.38 g
    material: steel
    geometry: {kind: point}
  washer_m3:
    description: Washer M3, steel (one per bolt, two per idler axle)
    quantity: 128
    mass_g: 0.12
    mass_source: estimate
    source_note: steel density x ring 7/3.2 x 0.5 mm = 0.12 g
    material: steel
    geometry: {kind: point}
  # ---------------------------------------------------------------- electronics
  imu_bno055:
    description: Adafruit BNO055 9-DOF absolute-orientation IMU board (one per foot and per thigh)
    quantity: 7
    mass_g: 3.0
    mass_source: estimate
    source_note: board ~26.7 x 20.3 mm, ~3 g as commonly listed for the Adafruit breakout; not weighed
    material: null
    geometry: {kind: box, size_mm: [26.7, 20.3, 4]}
  mcu_esp32_feather:
    description: MCU board (our choice, the thesis does not name it) - ESP32 Feather class, on the inner thigh
    quantity: 1
    mass_g: 7.0
    mass_source: estimate
    source_note: typical ESP32 Feather board 51 x 23 x 8 mm, ~7 g (estimate; the thesis names no MCU)
    material: null
    geometry: {kind: box, size_mm: [23, 51, 8]}
  battery_lipo_1s_500mah:
    description: Battery (our choice) - 1S LiPo 500 mAh pouch, on the inner thigh
    quantity: 1
    mass_g: 10.5
    mass_source: estimate
    source_note: typical 1S 500 mAh pouch 29 x 36 x 4.75 mm, ~10.5 g (estimate)
    material: null
    geometry: {kind: box, size_mm: [29, 36, 4.75]}
  # ---------------------------------------------------------------- lumped masses ("mass properties overridden")
  hip_weight:
    description: Hip mass (appendix B item 30) - steel disc on two MF126ZZ on the hip shaft; the upper-body mass
    quantity: 2
    mass_g: 797
    mass_source: estimate
    source_note: >-
      tuning knob: sized so the robot totals 3.7 kg (thesis sections 3.6 and 4.10.2);
      a steel disc 66/12 x 30.7 mm weighs 7850 x pi/4 x (66^2-12^2) x 30.7 mm3 = 0.797 kg
      (Ø66: clear of the CF tube 42 mm from the hip axis at every thigh angle)
    material: steel
    geometry: {kind: tube, outer_diameter_mm: 66, inner_diameter_mm: 12, length_mm: 30.7}
  thigh_mass:
    description: Thigh mass (appendix B item 38, inner leg) - steel block on the inner thigh shafts
    quantity: 2
    mass_g: 58
    mass_source: estimate
    source_note: >-
      tuning knob: the thesis overrides its mass properties; chosen so the inner thigh's
      mass matches the outer pair's (generated/params.yaml m_U); a steel block
      50 x 16.8 x 10 mm with two Ø6.2 bores (slides on the two shafts of a row, 40 mm
      apart) weighs 7850 x (8400 - 2 x 507) mm3 = 58 g
    material: steel
    geometry:
      kind: box
      size_mm: [50, 16.8, 10]
      bores:
        - {axis: y, diameter_mm: 6.2, at_mm: [-20, 0, 0]}
        - {axis: y, diameter_mm: 6.2, at_mm: [20, 0, 0]}
