# Printed parts (FACTS section 6 / thesis appendix B): PETG structure, TPU soles/rings/stops.
# `generator` names parts.registry.GENERATORS; `params` keys are the fields of that
# generator's params dataclass (mm / rad / enum values); omitted fields keep the
# generator's defaults (= the thesis robot's part). `print` names a profile below or is an
# inline mapping. weighed_mass_g: null until the part is weighed.
#
# `printer`: what `pdw print` checks the parts against and lays out the 3MF plates for
# (bed_mm: x, y, z of the build volume; margin_mm: kept clear along each bed edge, default 5;
# print_speed_mm_s: a rough mean extrusion speed, used for the rough print time only).
# Omitted: a generic 220 x 220 x 250 mm bed printer with a 0.4 mm nozzle.
printer:
  name: generic 220 x 220 x 250 mm bed (0.4 mm nozzle)
  bed_mm: [220, 220, 250]
  nozzle_mm: 0.4
  filament_diameter_mm: 1.75
  print_speed_mm_s: 60

print_profiles:
  petg_structural:      # joint pieces and feet: carry the fall load (peaks ~1-12 MPa, Table 4-1)
    perimeters: 3
    line_width_mm: 0.45
    layer_height_mm: 0.2
    top_layers: 4
    bottom_layers: 4
    infill_fraction: 0.20
  petg_light:           # bases, clamps, counterweights
    perimeters: 3
    line_width_mm: 0.45
    layer_height_mm: 0.2
    top_layers: 4
    bottom_layers: 3
    infill_fraction: 0.15
  petg_solid:           # spacers: thin walls, printed solid
    perimeters: 3
    line_width_mm: 0.45
    layer_height_mm: 0.15
    top_layers: 4
    bottom_layers: 4
    infill_fraction: 1.0
  tpu_soft:
    perimeters: 3
    line_width_mm: 0.45
    layer_height_mm: 0.2
    top_layers: 4
    bottom_layers: 4
    infill_fraction: 0.30

parts:
  # ------------------------------------------------------------------ feet and shanks
  foot_outer:
    description: Foot - shank (outer legs), circular segment R 120 with IMU pocket
    generator: foot
    # bore mouth 34.3 mm forward of the shank axis and tilted 7 deg: the shank shaft's line
    # (see knee_joint_shank_outer); IMU pocket moved forward to clear the hub; 20 mm wide
    # (the least the hub pattern allows) to keep mass off the foot end
    params: {variant: outer, shaft_offset_x_mm: 34.30, shaft_tilt_deg: 7, imu_pocket_x_mm: 18.0, width_mm: 20.0}
    material: petg
    print: petg_structural
    quantity: 2
    weighed_mass_g: null
  foot_inner:
    description: Foot - shank (inner legs), with the through hole of the shaft joining the inner feet
    generator: foot
    # the BOM's inner-feet link is read as a D4 x 100 shaft (the only spare D4 shafts); its
    # cross hole sits behind the (moved) shank-shaft hub; bore and pocket as foot_outer
    params: {variant: inner, cross_shaft_diameter_mm: 4.0, cross_shaft_x_mm: -30.0, shaft_offset_x_mm: 34.30, shaft_tilt_deg: 7, imu_pocket_x_mm: 18.0, width_mm: 20.0}
    material: petg
    print: petg_structural
    quantity: 2
    weighed_mass_g: null
  knee_joint_shank_outer:
    description: Knee joint - shank (outer legs)
    generator: knee_joint_shank
    # the D6 x 300 shank shaft leaves the bottom face at x = 3 mm, tilted 7 deg (lower end
    # forward) so the shank CoM lies forward of the knee-foot line (Table 3-2 l_BX); the 31.1 mm
    # bore makes the shaft bottom in the foot's 12 mm bore; body 45 mm moves the shaft up (l_B)
    # the knee axle is pressed in a 7.1 mm plate at the bed face, next to the thigh's
    # bearings (short overhang), the knee pulley outside it; the body starts 11.5 mm below
    # the axis, clear of the pulley and the belt (r <= 8.4)
    params: {variant: outer, body_length_mm: 45, shaft_offset_x_mm: 3, shaft_bore_depth_mm: 31.1, shaft_tilt_deg: 7, knee_plates: bottom, knee_plate_thickness_mm: 7.1, body_top_y_mm: 11.5}
    material: petg
    print: petg_structural
    quantity: 2
    weighed_mass_g: null
  knee_joint_shank_inner:
    description: Knee joint - shank (inner leg pair, one piece)
    generator: knee_joint_shank
    # shafts as knee_joint_shank_outer; a 20 mm lightening window between the two rows
    # a clevis: two 7 mm plates flank a 61 mm slot in which the inner thigh's knee piece
    # (60 mm) turns; the bridge below 16 mm clears its lobe (r 14); shaft rows 68 mm apart
    # (z = +-34) so the shank shafts pass outside the thigh piece
    params: {variant: inner, core_window_mm: 20.0, body_length_mm: 45, shaft_offset_x_mm: 3, shaft_bore_depth_mm: 31.1, shaft_tilt_deg: 7, lateral_row_pitch_mm: 68.0, knee_plates: both, knee_plate_thickness_mm: 7.0, body_top_y_mm: 16.0, clevis_gap_mm: 61.0}
    material: petg
    print: petg_structural
    quantity: 1
    weighed_mass_g: null
  # ------------------------------------------------------------------ thighs
  hip_joint_thigh_outer:
    description: Hip joint - thigh (outer legs), with the CF-tube seat
    generator: hip_joint_thigh
    # body lengths 58 + 54 leave 276 - 112 = 164 mm between the faces: a 200 mm shaft
    # with 18 mm in each bore; the CF tube 42 mm above the hip axis (clear of the Ø66 hip
    # weights over the whole swing), its TPU rings in a saddle under the two clamps
    params: {variant: outer, body_length_mm: 58.0, cf_offset_y_mm: -42.0, cf_ring_diameter_mm: 16.7}
    material: petg
    print: petg_structural
    quantity: 2
    weighed_mass_g: null
  hip_joint_thigh_inner:
    description: Hip joint - thigh (inner leg pair, one piece, 4 shafts)
    generator: hip_joint_thigh
    # the hip shaft's centre spacer (Ø10) lies in the passage between the two bearings
    params: {variant: inner, body_length_mm: 58.0, passage_diameter_mm: 10.5}
    material: petg
    print: petg_structural
    quantity: 1
    weighed_mass_g: null
  knee_joint_thigh_outer:
    description: Knee joint - thigh (outer legs), 604ZZ seats and the knee-stop face
    generator: knee_joint_thigh
    # the knee lobe 10 mm thick at the top face (the axle's inner collar and spacer sit on
    # its bed side); the stop lug reaches the shank body's front face 16 mm below the axis
    params: {variant: outer, body_length_mm: 54.0, lobe_thickness_mm: 10.0, stop_lug_height_mm: 16.0, stop_lug_length_mm: 30.0}
    material: petg
    print: petg_structural
    quantity: 2
    weighed_mass_g: null
  knee_joint_thigh_inner:
    description: Knee joint - thigh (inner leg pair, one piece)
    generator: knee_joint_thigh
    # two 604ZZ stacked in each seat; the Ø9 passage holds the axle's two L21 spacers
    params: {variant: inner, body_length_mm: 54.0, bearings_per_seat: 2, passage_diameter_mm: 9.0, stop_lug_length_mm: 30.0}
    material: petg
    print: petg_structural
    quantity: 1
    weighed_mass_g: null
  clamp:
    description: Clamp of the carbon-fibre tube (in its TPU clamping ring) on the outer hip pieces
    generator: clamp
    # channel = ring + 0.1 mm, 0.3 mm off the mounting face: the cap is placed where it
    # meets the ring, 0.3 mm from the saddle; the screws close that gap to squeeze the ring
    params: {channel_diameter_mm: 16.8}
    material: petg
    print: petg_light
    quantity: 4
    weighed_mass_g: null
  idler_base_smooth:
    description: Smooth idler base (outer thighs, 2 smooth idlers each)
    generator: idler_base
    params: {variant: smooth}
    material: petg
    print: petg_light
    quantity: 4
    weighed_mass_g: null
  idler_base_toothed:
    description: Idler base (outer thighs, 2 toothed idlers each, belt tensioning slot)
    generator: idler_base
    params: {variant: toothed}
    material: petg
    print: petg_light
    quantity: 2
    weighed_mass_g: null
  imu_base_outer:
    description: IMU base (outer thighs)
    generator: imu_base
    params: {variant: outer}
    material: petg
    print: petg_light
    quantity: 2
    weighed_mass_g: null
  imu_base_inner:
    description: IMU base (inner thigh, 4 shafts)
    generator: imu_base
    params: {variant: inner}
    material: petg
    print: petg_light
    quantity: 1
    weighed_mass_g: null
  imu_counterweight:
    description: IMU counterweight (mirrors each thigh IMU across its base)
    generator: imu_counterweight
    params: {}
    material: petg
    print: petg_solid
    quantity: 3
    weighed_mass_g: null
  # ------------------------------------------------------------------ spacers
  spacer_id4_l3p45:
    description: Spacer ID4 L3.45 (outer knee axles)
    generator: spacer
    params: {inner_diameter_mm: 4.0, length_mm: 3.45, outer_diameter_mm: 8.0}
    material: petg
    print: petg_solid
    quantity: 4
    weighed_mass_g: null
  spacer_id4_l21:
    description: Spacer ID4 L21 (inner knee axle)
    generator: spacer
    params: {inner_diameter_mm: 4.0, length_mm: 21.0, outer_diameter_mm: 8.0}
    material: petg
    print: petg_solid
    quantity: 2
    weighed_mass_g: null
  spacer_id6_l2:
    description: Spacer ID6 L2 (hip shaft)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 2.0}
    material: petg
    print: petg_solid
    quantity: 2
    weighed_mass_g: null
  spacer_id6_l3p45:
    description: Spacer ID6 L3.45 (hip shaft)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 3.45}
    material: petg
    print: petg_solid
    quantity: 4
    weighed_mass_g: null
  spacer_id6_l10:
    description: Spacer ID6 L10 (outer thigh shafts)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 10.0}
    material: petg
    print: petg_solid
    quantity: 8
    weighed_mass_g: null
  spacer_id6_l11:
    description: Spacer ID6 L11 (hip shaft, centre)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 11.0}
    material: petg
    print: petg_solid
    quantity: 1
    weighed_mass_g: null
  spacer_id6_l15:
    # Appendix B item 51: the length is illegible in the OCR ("Spffﬁ;g[;?r?m"). 15 mm is
    # our choice (between the legible L11 and L21); used on the four shank shafts.
    description: Spacer ID6, length illegible in the thesis (15 mm chosen), shank shafts
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 15.0}
    material: petg
    print: petg_solid
    quantity: 4
    weighed_mass_g: null
  spacer_id6_l21:
    description: Spacer ID6 L21 (inner thigh shafts)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 21.0}
    material: petg
    print: petg_solid
    quantity: 2
    weighed_mass_g: null
  spacer_id6_l34:
    description: Spacer ID6 L34 (inner thigh shafts)
    generator: spacer
    params: {inner_diameter_mm: 6.0, length_mm: 34.0}
    material: petg
    print: petg_solid
    quantity: 2
    weighed_mass_g: null
  # ------------------------------------------------------------------ TPU
  sole:
    description: Foot sole, TPU (all four feet)
    generator: sole
    params: {width_mm: 16}
    material: tpu
    print: tpu_soft
    quantity: 4
    weighed_mass_g: null
  clamping_ring:
    description: Clamping ring, TPU, around the carbon-fibre tube in each clamp
    generator: clamping_ring
    params: {grip_mm: 0.15}   # a press on the tube (bore 12.55): inside the press band
    material: tpu
    print: tpu_soft
    quantity: 4
    weighed_mass_g: null
  knee_stop:
    description: Knee stop pad, TPU, on each knee-joint-thigh stop face
    generator: knee_stop
    params: {}
    material: tpu
    print: tpu_soft
    quantity: 4
    weighed_mass_g: null
