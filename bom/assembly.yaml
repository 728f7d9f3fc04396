# The assembly: which parts make up each rigid segment and where they sit.
# Frames (docs/CONTRACT_ISSUE2.md): origin on the proximal joint axis (hip axis for the hip
# and thighs, knee axis for shanks), x forward, y along the segment towards its distal end
# (down when the legs hang), z = x cross y = the robot's left = the joint axis.
# position_mm: where the part's own origin goes (printed parts: their generator frame, bed
# at z = 0, so a part of thickness T centred on a plane z0 sits at z0 - T/2; primitives:
# their centre). axis: the part's local z goes along this direction; rotation_deg: extrinsic
# rotations about segment x, then y, then z. mirror_z: also place a copy reflected at -z.
# adjustable: the coordinate of position_mm along `direction` must stay in [min_mm, max_mm]
# (checked for the listed copy; the mirrored copy follows symmetrically).
# Lateral layout (our choice; thesis figures are missing): outer physical legs on the planes
# z = +-110 (thigh pieces) / +-133.45 (shank rows), inner thigh rows at z = +-20, inner shank
# rows at z = +-34 (its clevis flanks the inner thigh's knee piece).
# Lateral (z) stacking is the assembled one: `pdw assembly` intersects every placed solid at
# the zero pose (no undeclared overlap, every fit below in its band); z does not enter the
# planar model.

knee_stop:                       # thesis Table 3-2 and section 4.5
  stiffness_nm_per_rad: 880
  damping_nms_per_rad: 26
  hyperextension_deg: 1.0

# Declared fits (pdw assembly): the inner part (a bought shaft or bearing) sits in the outer
# one with the diametral clearance band of its kind (parts/fits.py FIT_CLEARANCE_MM:
# slip, passage, press, bearing_seat, line_to_line). Every other pair of placed solids must
# not intersect. Names are "<segment>/<placement label>"; a mirrored line pairs with its
# mirrored partner.
fits:
  - {inner: outer_shank/knee axle, outer: outer_shank/knee piece, kind: press}
  - {inner: inner_shank/knee axle, outer: inner_shank/knee piece, kind: press}
  - {inner: outer_thigh/hip bearings inner face, outer: outer_thigh/hip piece, kind: bearing_seat}
  - {inner: outer_thigh/hip bearings outer face, outer: outer_thigh/hip piece, kind: bearing_seat}
  - {inner: outer_thigh/knee bearings inner face, outer: outer_thigh/knee piece, kind: bearing_seat}
  - {inner: outer_thigh/knee bearings outer face, outer: outer_thigh/knee piece, kind: bearing_seat}
  - {inner: inner_thigh/hip bearings, outer: inner_thigh/hip piece, kind: bearing_seat}
  - {inner: inner_thigh/knee bearings, outer: inner_thigh/knee piece, kind: bearing_seat}
  - {inner: inner_thigh/knee bearings second, outer: inner_thigh/knee piece, kind: bearing_seat}
  - {inner: outer_shank/shank shaft, outer: outer_shank/knee hub, kind: line_to_line}
  - {inner: hip/hip shaft, outer: outer_thigh/hip bearings inner face, kind: line_to_line}
  - {inner: inner_thigh/rear thigh shafts, outer: inner_thigh/thigh masses, kind: slip}
  - {inner: inner_thigh/front thigh shafts, outer: inner_thigh/thigh masses, kind: slip}
  - {inner: outer_thigh/CF tube, outer: outer_thigh/CF ring A, kind: press}
  - {inner: outer_thigh/CF tube, outer: outer_thigh/CF ring B, kind: press}

segments:
  # ======================================================================= hip
  hip:
    length_mm: null              # no distal joint
    lateral_mm: []
    placements:
      - {part: shaft_6x300, label: hip shaft, position_mm: [0, 0, 0], axis: [0, 0, 1]}
      # the upper-body mass: two symmetric steel discs on bearings (they need not turn with
      # the belt-driven hip shaft); slide along z to set the hip inertia
      - part: hip_weight
        label: hip weights
        position_mm: [0, 0, 60]
        axis: [0, 0, 1]
        mirror_z: true
        adjustable: {direction: [0, 0, 1], min_mm: 49, max_mm: 62}
      - {part: bearing_mf126zz, label: hip-weight bearings, quantity: 2, position_mm: [0, 0, 60], mirror_z: true}
      - {part: collar_6mm, label: hip-weight retaining collars, position_mm: [0, 0, 82.8], mirror_z: true}
      - {part: collar_6mm, label: hip-shaft end collars, position_mm: [0, 0, 146], mirror_z: true}
      - {part: pulley_gt2_16t_6mm, label: hip belt pulleys, position_mm: [0, 0, 132], mirror_z: true}
      - {part: spacer_id6_l2, label: spacer outer hip piece / pulley, position_mm: [0, 0, 120], mirror_z: true}
      - {part: spacer_id6_l3p45, label: spacer inner hip piece / weight, position_mm: [0, 0, 30], mirror_z: true}
      - {part: spacer_id6_l3p45, label: spacer weight / collar, position_mm: [0, 0, 75.35], mirror_z: true}
      - {part: spacer_id6_l11, label: centre spacer, position_mm: [0, 0, -5.5]}

  # ======================================================================= outer thighs
  # both physical outer thighs (z = +-110) and the carbon-fibre tube joining them
  outer_thigh:
    length_mm: 276               # Table 3-2 L_U
    lateral_mm: [110, -110]
    placements:
      - {part: hip_joint_thigh_outer, label: hip piece, position_mm: [0, 0, 100], mirror_z: true}
      # one bearing seated from each face of the hip piece (z 100 ... 120)
      - {part: bearing_mf126zz, label: hip bearings inner face, position_mm: [0, 0, 102], mirror_z: true}
      - {part: bearing_mf126zz, label: hip bearings outer face, position_mm: [0, 0, 118], mirror_z: true}
      - {part: cf_tube_12p7x300, label: CF tube, position_mm: [0, -42, 0], axis: [0, 0, 1]}
      - {part: clamp, label: CF clamp A, position_mm: [0, -42.3, 100], rotation_deg: [0, 0, 180], mirror_z: true}
      - {part: clamp, label: CF clamp B, position_mm: [0, -42.3, 110], rotation_deg: [0, 0, 180], mirror_z: true}
      - {part: clamping_ring, label: CF ring A, position_mm: [0, -42, 101], mirror_z: true}
      - {part: clamping_ring, label: CF ring B, position_mm: [0, -42, 111], mirror_z: true}
      - {part: screw_m3x14, label: clamp screws, quantity: 4, position_mm: [0, -49, 110], mirror_z: true}
      - {part: nut_m3, label: clamp nuts, quantity: 4, position_mm: [0, -49, 110], mirror_z: true}
      - {part: washer_m3, label: clamp washers, quantity: 4, position_mm: [0, -49, 110], mirror_z: true}
      - {part: shaft_6x200, label: rear thigh shaft, position_mm: [-20, 140, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: shaft_6x200, label: front thigh shaft, position_mm: [20, 140, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: upper hub rear, position_mm: [-20, 62, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: upper hub front, position_mm: [20, 62, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: lower hub rear, position_mm: [-20, 218, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: lower hub front, position_mm: [20, 218, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: screw_m3x10, label: upper hub screws, quantity: 8, position_mm: [0, 62, 110], mirror_z: true}
      - {part: screw_m3x10, label: lower hub screws, quantity: 8, position_mm: [0, 218, 110], mirror_z: true}
      - {part: nut_m3, label: upper hub nuts, quantity: 8, position_mm: [0, 62, 110], mirror_z: true}
      - {part: nut_m3, label: lower hub nuts, quantity: 8, position_mm: [0, 218, 110], mirror_z: true}
      - {part: washer_m3, label: upper hub washers, quantity: 8, position_mm: [0, 62, 110], mirror_z: true}
      - {part: washer_m3, label: lower hub washers, quantity: 8, position_mm: [0, 218, 110], mirror_z: true}
      - {part: knee_joint_thigh_outer, label: knee piece, position_mm: [0, 276, 100], mirror_z: true}
      - {part: bearing_604zz, label: knee bearings inner face, position_mm: [0, 276, 112], mirror_z: true}
      - {part: bearing_604zz, label: knee bearings outer face, position_mm: [0, 276, 118], mirror_z: true}
      # the pad on the stop arm's face: its flat pose at (16, 299) turned about the knee axis
      # by the stop's 1 deg hyperextension, so the shank's front face meets it at 1 deg
      - {part: knee_stop, label: knee stop pad, position_mm: [16.399, 298.717, 129.5], rotation_deg: [0, -90, -1], mirror_z: true}
      # belt tensioner ("the pulley assembly ... constitutes the predominant mass of the thigh")
      - {part: idler_base_smooth, label: upper smooth idler base, position_mm: [0, 80, 105], mirror_z: true}
      - {part: idler_base_smooth, label: lower smooth idler base, position_mm: [0, 150, 105], mirror_z: true}
      - part: idler_base_toothed
        label: tensioner idler base
        position_mm: [0, 120, 105]
        mirror_z: true
        adjustable: {direction: [0, 1, 0], min_mm: 70, max_mm: 170}
      - {part: idler_gt2_16t_smooth, label: upper smooth idlers, quantity: 2, position_mm: [0, 88, 134.5], mirror_z: true}
      - {part: idler_gt2_16t_smooth, label: lower smooth idlers, quantity: 2, position_mm: [0, 158, 134.5], mirror_z: true}
      - {part: idler_gt2_16t_toothed, label: tensioner idlers, quantity: 2, position_mm: [0, 128, 134.5], mirror_z: true}
      - {part: screw_m3x25, label: upper idler axles, quantity: 2, position_mm: [0, 88, 115], mirror_z: true}
      - {part: screw_m3x25, label: lower idler axles, quantity: 2, position_mm: [0, 158, 115], mirror_z: true}
      - {part: screw_m3x25, label: tensioner idler axles, quantity: 2, position_mm: [0, 128, 115], mirror_z: true}
      - {part: nut_m3, label: upper idler nuts, quantity: 2, position_mm: [0, 88, 106], mirror_z: true}
      - {part: nut_m3, label: lower idler nuts, quantity: 2, position_mm: [0, 158, 106], mirror_z: true}
      - {part: nut_m3, label: tensioner idler nuts, quantity: 2, position_mm: [0, 128, 106], mirror_z: true}
      - {part: washer_m3, label: upper idler washers, quantity: 4, position_mm: [0, 88, 120.5], mirror_z: true}
      - {part: washer_m3, label: lower idler washers, quantity: 4, position_mm: [0, 158, 120.5], mirror_z: true}
      - {part: washer_m3, label: tensioner idler washers, quantity: 4, position_mm: [0, 128, 120.5], mirror_z: true}
      - {part: spacer_id6_l10, label: shaft spacers upper rear, position_mm: [-20, 101, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: spacer_id6_l10, label: shaft spacers upper front, position_mm: [20, 101, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: spacer_id6_l10, label: shaft spacers lower rear, position_mm: [-20, 166, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: spacer_id6_l10, label: shaft spacers lower front, position_mm: [20, 166, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: collar_6mm, label: tensioner collar rear, position_mm: [-20, 115, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: collar_6mm, label: tensioner collar front, position_mm: [20, 115, 110], axis: [0, 1, 0], mirror_z: true}
      # IMU far from the hip; the counterweight on the other face of the same base
      - {part: imu_base_outer, label: IMU base, position_mm: [0, 185, 105], mirror_z: true}
      - {part: collar_6mm, label: IMU-base collar rear, position_mm: [-20, 180, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: collar_6mm, label: IMU-base collar front, position_mm: [20, 180, 110], axis: [0, 1, 0], mirror_z: true}
      - {part: imu_bno055, label: thigh IMU, position_mm: [0, 197, 120], mirror_z: true}
      - {part: imu_counterweight, label: thigh IMU counterweight, position_mm: [0, 197, 101], mirror_z: true}
      - {part: screw_nylon_m2p5x10, label: IMU screws, quantity: 4, position_mm: [0, 197, 116], mirror_z: true}
      - {part: nut_nylon_m2p5, label: IMU nuts, quantity: 4, position_mm: [0, 197, 106], mirror_z: true}
      - {part: belt_gt2_600, label: timing belt, position_mm: [0, 138, 134.5], mirror_z: true}

  # ======================================================================= outer shanks
  outer_shank:
    length_mm: 324               # Table 3-2 L_B: knee to the shank end on the foot circle
    lateral_mm: [130, -130]
    foot: {radius_mm: 120, eps_rad: 0.3662}
    placements:
      # the knee stack along the axle (z): collar 100.55-106.55, spacer -110, the thigh's
      # lobe and its two 604ZZ 110-120, spacer -123.45, the piece's plate -130.55 (axle
      # pressed), knee pulley -144.55 (the belt plane 131.5-137.5), collar -150.55
      - {part: knee_joint_shank_outer, label: knee piece, position_mm: [0, 0, 123.45], mirror_z: true}
      - {part: shaft_4x50, label: knee axle, position_mm: [0, 0, 125.55], axis: [0, 0, 1], mirror_z: true}
      - {part: collar_4mm, label: knee axle collar inner, position_mm: [0, 0, 103.55], mirror_z: true}
      - {part: collar_4mm, label: knee axle collar outer, position_mm: [0, 0, 147.55], mirror_z: true}
      - {part: spacer_id4_l3p45, label: knee axle spacer inner, position_mm: [0, 0, 106.55], mirror_z: true}
      - {part: spacer_id4_l3p45, label: knee axle spacer outer, position_mm: [0, 0, 120], mirror_z: true}
      # the BOM has one 4 mm-bore pulley and five 6 mm ones: we read one outer knee pulley
      # as 4 mm bore and the other as a 6 mm-bore pulley (on a sleeve); 2 x 6 mm are spares
      - {part: pulley_gt2_16t_4mm, label: left knee pulley, position_mm: [0, 0, 137.55]}
      - {part: pulley_gt2_16t_6mm, label: right knee pulley, position_mm: [0, 0, -137.55]}
      # shank shaft tilted 7 deg (lower end forward) from the knee piece's bore mouth
      # (3, 45) to the foot's bore mouth (34.3, 299.95): puts the shank CoM forward (l_BX)
      - {part: shaft_6x300, label: shank shaft, position_mm: [17.49, 163.01, 133.45], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: hub_6mm, label: knee hub, position_mm: [3.49, 48.97, 133.45], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: hub_6mm, label: foot hub, position_mm: [33.82, 295.98, 133.45], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: screw_m3x20, label: knee hub screws, quantity: 4, position_mm: [3.49, 48.97, 133.45], mirror_z: true}
      - {part: nut_m3, label: knee hub nuts, quantity: 4, position_mm: [3.49, 48.97, 133.45], mirror_z: true}
      - {part: washer_m3, label: knee hub washers, quantity: 4, position_mm: [3.49, 48.97, 133.45], mirror_z: true}
      - {part: screw_m3x20, label: foot hub screws, quantity: 4, position_mm: [33.82, 295.98, 133.45], mirror_z: true}
      - {part: nut_m3, label: foot hub nuts, quantity: 4, position_mm: [33.82, 295.98, 133.45], mirror_z: true}
      - {part: washer_m3, label: foot hub washers, quantity: 4, position_mm: [33.82, 295.98, 133.45], mirror_z: true}
      # two equal collars moved symmetrically about the CoM change I_B at constant mass;
      # here the upper one sits against the knee hub and the lower one 33 mm below it: with
      # the thigh masses against their hubs, the position (of those screened) with the
      # smallest max |lambda| on the required inclines whose 3D transients after ramp 3's
      # slope changes end within 7 steps (section 5.6.3: 3-4 steps in Adams)
      - part: collar_6mm
        label: upper inertia collar
        position_mm: [4.46, 56.91, 133.45]
        axis: [0.12187, 0.99255, 0]
        mirror_z: true
        adjustable: {direction: [0.12187, 0.99255, 0], min_mm: 57, max_mm: 274.8}
      - part: collar_6mm
        label: lower inertia collar
        position_mm: [8.48, 89.63, 133.45]
        axis: [0.12187, 0.99255, 0]
        mirror_z: true
        adjustable: {direction: [0.12187, 0.99255, 0], min_mm: 57, max_mm: 274.8}
      - {part: spacer_id6_l15, label: foot-hub spacer, position_mm: [31.5, 277.12, 133.45], axis: [0.12187, 0.99255, 0], mirror_z: true}
      # foot origin = foot-circle centre = (R sin eps, L_B - R cos eps) = (42.97, 211.96)
      - {part: foot_outer, label: foot, position_mm: [42.97, 211.96, 123.45], mirror_z: true}
      - {part: sole, label: sole, position_mm: [42.97, 211.96, 125.45], mirror_z: true}
      - {part: imu_bno055, label: foot IMU, position_mm: [60.97, 312.45, 143.45], mirror_z: true}
      - {part: screw_nylon_m2p5x6, label: foot IMU screws, quantity: 4, position_mm: [60.97, 312.45, 142.45], mirror_z: true}
      - {part: nut_nylon_m2p5, label: foot IMU nuts, quantity: 4, position_mm: [60.97, 312.45, 138.45], mirror_z: true}

  # ======================================================================= inner thigh
  # one wide thigh for the inner pair: four shafts in two rows (z = +-20), MCU and battery
  inner_thigh:
    length_mm: 276
    lateral_mm: [20, -20]
    placements:
      - {part: hip_joint_thigh_inner, label: hip piece, position_mm: [0, 0, -30]}
      # the piece (z -30 ... 30) seats one bearing from each face; the BOM's second bearing
      # of each face has no seat of its own (it is counted at the same place)
      - {part: bearing_mf126zz, label: hip bearings, quantity: 2, position_mm: [0, 0, 28], mirror_z: true}
      - {part: shaft_6x200, label: rear thigh shafts, position_mm: [-20, 140, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: shaft_6x200, label: front thigh shafts, position_mm: [20, 140, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: upper hub rear, position_mm: [-20, 62, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: upper hub front, position_mm: [20, 62, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: lower hub rear, position_mm: [-20, 218, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: hub_6mm, label: lower hub front, position_mm: [20, 218, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: screw_m3x10, label: upper hub screws, quantity: 8, position_mm: [0, 62, 20], mirror_z: true}
      - {part: screw_m3x10, label: lower hub screws, quantity: 8, position_mm: [0, 218, 20], mirror_z: true}
      - {part: nut_m3, label: upper hub nuts, quantity: 8, position_mm: [0, 62, 20], mirror_z: true}
      - {part: nut_m3, label: lower hub nuts, quantity: 8, position_mm: [0, 218, 20], mirror_z: true}
      - {part: washer_m3, label: upper hub washers, quantity: 8, position_mm: [0, 62, 20], mirror_z: true}
      - {part: washer_m3, label: lower hub washers, quantity: 8, position_mm: [0, 218, 20], mirror_z: true}
      - {part: knee_joint_thigh_inner, label: knee piece, position_mm: [0, 276, -30]}
      # two 604ZZ stacked in each face's seat (z 22 ... 30)
      - {part: bearing_604zz, label: knee bearings, position_mm: [0, 276, 28], mirror_z: true}
      - {part: bearing_604zz, label: knee bearings second, position_mm: [0, 276, 24], mirror_z: true}
      # on the stop arm's face, against the front face of the shank piece's bridge (turned by
      # the stop's 1 deg about the knee axis, like the outer pads)
      - {part: knee_stop, label: knee stop pads, position_mm: [16.399, 298.717, 20], rotation_deg: [0, -90, -1], mirror_z: true}
      - {part: imu_base_inner, label: IMU base, position_mm: [0, 185, -25]}
      - {part: collar_6mm, label: IMU-base collars rear, position_mm: [-20, 180, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: collar_6mm, label: IMU-base collars front, position_mm: [20, 180, 20], axis: [0, 1, 0], mirror_z: true}
      - {part: imu_bno055, label: thigh IMU, position_mm: [0, 197, 30]}
      - {part: imu_counterweight, label: thigh IMU counterweight, position_mm: [0, 197, -29]}
      - {part: screw_nylon_m2p5x10, label: IMU screws, quantity: 4, position_mm: [0, 197, 27]}
      - {part: nut_nylon_m2p5, label: IMU nuts, quantity: 4, position_mm: [0, 197, -24]}
      # the overridden "thigh mass" items: lumped steel blocks, slide along the shafts; set
      # against the upper hubs (74.4: the lowest they go), where the gait is the most stable
      - part: thigh_mass
        label: thigh masses
        position_mm: [0, 74.4, 20]
        mirror_z: true
        adjustable: {direction: [0, 1, 0], min_mm: 74.4, max_mm: 170}
      - {part: spacer_id6_l34, label: thigh-mass spacer left, position_mm: [-20, 92, 20], axis: [0, 1, 0], mirror_z: false}
      - {part: spacer_id6_l34, label: thigh-mass spacer right, position_mm: [-20, 92, -20], axis: [0, 1, 0]}
      - {part: spacer_id6_l21, label: IMU-base spacers, position_mm: [20, 155, 20], axis: [0, 1, 0], mirror_z: true}
      # MCU and battery (section 4.6: adjustable along the shafts to set l_U)
      - part: mcu_esp32_feather
        label: MCU
        position_mm: [0, 84, 8]
        adjustable: {direction: [0, 1, 0], min_mm: 80, max_mm: 200}
      - part: battery_lipo_1s_500mah
        label: battery
        position_mm: [0, 80, -8]
        adjustable: {direction: [0, 1, 0], min_mm: 80, max_mm: 200}

  # ======================================================================= inner shank
  # the inner pair's shanks (rows z = +-20) with one knee piece and the two feet joined
  inner_shank:
    length_mm: 324
    lateral_mm: [20, -20]
    foot: {radius_mm: 120, eps_rad: 0.3662}
    placements:
      # a clevis (z -44 ... 44): its plates (+-30.5 ... +-37.5) flank the thigh piece
      # (+-30); the axle pressed in both plates, two collars outside each (37.5 ... 49.5),
      # the two L21 spacers inside the thigh piece between its bearings' inner races
      - {part: knee_joint_shank_inner, label: knee piece, position_mm: [0, 0, -44]}
      - {part: shaft_4x100, label: knee axle, position_mm: [0, 0, 0], axis: [0, 0, 1]}
      - {part: collar_4mm, label: knee axle collars outer, position_mm: [0, 0, 46.5], mirror_z: true}
      - {part: collar_4mm, label: knee axle collars inner, position_mm: [0, 0, 40.5], mirror_z: true}
      - {part: spacer_id4_l21, label: knee axle spacers, position_mm: [0, 0, 1], mirror_z: true}
      # shank shafts tilted 7 deg (lower end forward) from the knee piece's bore mouth
      # (3, 45) to the foot's bore mouth (34.3, 299.95): puts the shank CoM forward (l_BX)
      - {part: shaft_6x300, label: shank shafts, position_mm: [17.49, 163.01, 34], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: hub_6mm, label: knee hubs, position_mm: [3.49, 48.97, 34], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: hub_6mm, label: foot hubs, position_mm: [33.82, 295.98, 34], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: screw_m3x20, label: knee hub screws, quantity: 4, position_mm: [3.49, 48.97, 34], mirror_z: true}
      - {part: nut_m3, label: knee hub nuts, quantity: 4, position_mm: [3.49, 48.97, 34], mirror_z: true}
      - {part: washer_m3, label: knee hub washers, quantity: 4, position_mm: [3.49, 48.97, 34], mirror_z: true}
      - {part: screw_m3x20, label: foot hub screws, quantity: 4, position_mm: [33.82, 295.98, 34], mirror_z: true}
      - {part: nut_m3, label: foot hub nuts, quantity: 4, position_mm: [33.82, 295.98, 34], mirror_z: true}
      - {part: washer_m3, label: foot hub washers, quantity: 4, position_mm: [33.82, 295.98, 34], mirror_z: true}
      - part: collar_6mm
        label: upper inertia collars
        position_mm: [4.46, 56.91, 34]
        axis: [0.12187, 0.99255, 0]
        mirror_z: true
        adjustable: {direction: [0.12187, 0.99255, 0], min_mm: 57, max_mm: 274.8}
      - part: collar_6mm
        label: lower inertia collars
        position_mm: [8.48, 89.63, 34]
        axis: [0.12187, 0.99255, 0]
        mirror_z: true
        adjustable: {direction: [0.12187, 0.99255, 0], min_mm: 57, max_mm: 274.8}
      - {part: spacer_id6_l15, label: foot-hub spacers, position_mm: [31.5, 277.12, 34], axis: [0.12187, 0.99255, 0], mirror_z: true}
      - {part: foot_inner, label: feet, position_mm: [42.97, 211.96, 24.0], mirror_z: true}
      - {part: sole, label: soles, position_mm: [42.97, 211.96, 26.0], mirror_z: true}
      # the shaft joining the inner feet, through their cross holes (foot x = -30, deck middle)
      - {part: shaft_4x100, label: inner-feet link, position_mm: [12.97, 307.95, 0], axis: [0, 0, 1]}
      - {part: collar_4mm, label: inner-feet link collars, position_mm: [12.97, 307.95, 47], mirror_z: true}
      - {part: imu_bno055, label: foot IMUs, position_mm: [60.97, 312.45, 44], mirror_z: true}
      - {part: screw_nylon_m2p5x6, label: foot IMU screws, quantity: 4, position_mm: [60.97, 312.45, 43], mirror_z: true}
      - {part: nut_nylon_m2p5, label: foot IMU nuts, quantity: 4, position_mm: [60.97, 312.45, 39], mirror_z: true}
