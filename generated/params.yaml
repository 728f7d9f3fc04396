# Planar walker parameters of the design in bom/, derived by `pdw parts` (do not edit:
# generated). SI units. Per leg: thigh (U) and shank+foot (B) mass, inertia about the
# segment CoM (sagittal axis), length, CoM offset along (l) and across (l_X, forward) the
# segment axis; R, eps: foot; k, d, knee_stop: knee stop. nominal/range: Table 3-2
# (bom/targets.yaml); deviation = value - nominal. Read with
# pipeline.model.PlanarWalker.from_params_dict.
legs:
  outer:
    m_U:
      value: 0.663269264
      unit: kg
      nominal: 0.42
      range:
      - 0.32
      - 0.52
      deviation: 0.243269264
      deviation_pct: 57.9212533
      in_range: false
    I_U:
      value: 0.00587541443
      unit: kg*m^2
      nominal: 0.0028
      range:
      - 0.0015
      - 0.0078
      deviation: 0.00307541443
      deviation_pct: 109.83623
      in_range: true
    L_U:
      value: 0.276
      unit: m
      nominal: 0.276
      range:
      - 0.226
      - 0.326
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    l_U:
      value: 0.122135112
      unit: m
      nominal: 0.12
      range:
      - 0.1
      - 0.14
      deviation: 0.00213511169
      deviation_pct: 1.77925974
      in_range: true
    l_UX:
      value: 0.000500906894
      unit: m
      nominal: 0.0
      range: null
      deviation: 0.000500906894
      deviation_pct: null
      in_range: null
    m_B:
      value: 0.338404131
      unit: kg
      nominal: 0.26
      range:
      - 0.1804
      - 0.3404
      deviation: 0.0784041311
      deviation_pct: 30.1554351
      in_range: true
    I_B:
      value: 0.00521650526
      unit: kg*m^2
      nominal: 0.0032
      range:
      - 0.0012
      - 0.0052
      deviation: 0.00201650526
      deviation_pct: 63.0157892
      in_range: false
    L_B:
      value: 0.324
      unit: m
      nominal: 0.324
      range:
      - 0.274
      - 0.374
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    l_B:
      value: 0.164054342
      unit: m
      nominal: 0.1411
      range:
      - 0.1211
      - 0.1611
      deviation: 0.0229543421
      deviation_pct: 16.2681376
      in_range: false
    l_BX:
      value: 0.0196071853
      unit: m
      nominal: 0.0227
      range:
      - 0.0167
      - 0.0287
      deviation: -0.00309281467
      deviation_pct: -13.6247342
      in_range: true
    R:
      value: 0.12
      unit: m
      nominal: 0.12
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
    eps:
      value: 0.3662
      unit: rad
      nominal: 0.3662
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
    foot_arc:
      value: 0.5
      unit: rad
      nominal: 0.3662
      range: null
      deviation: 0.1338
      deviation_pct: 36.5374113
      in_range: null
    k:
      value: 880.0
      unit: N*m/rad
      nominal: 880.0
      range:
      - 490.0
      - 1270.0
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    d:
      value: 26.0
      unit: N*m*s/rad
      nominal: 26.0
      range:
      - 16.0
      - 36.0
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    knee_stop:
      value: 0.0174532925
      unit: rad
      nominal: 0.0174532925
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
  inner:
    m_U:
      value: 0.650171045
      unit: kg
      nominal: 0.42
      range:
      - 0.32
      - 0.52
      deviation: 0.230171045
      deviation_pct: 54.8026297
      in_range: false
    I_U:
      value: 0.00466872242
      unit: kg*m^2
      nominal: 0.0028
      range:
      - 0.0015
      - 0.0078
      deviation: 0.00186872242
      deviation_pct: 66.7400864
      in_range: true
    L_U:
      value: 0.276
      unit: m
      nominal: 0.276
      range:
      - 0.226
      - 0.326
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    l_U:
      value: 0.133406193
      unit: m
      nominal: 0.12
      range:
      - 0.1
      - 0.14
      deviation: 0.013406193
      deviation_pct: 11.1718275
      in_range: true
    l_UX:
      value: 0.000364233455
      unit: m
      nominal: 0.0
      range: null
      deviation: 0.000364233455
      deviation_pct: null
      in_range: null
    m_B:
      value: 0.3561258
      unit: kg
      nominal: 0.26
      range:
      - 0.1804
      - 0.3404
      deviation: 0.0961258005
      deviation_pct: 36.9714617
      in_range: false
    I_B:
      value: 0.00545502236
      unit: kg*m^2
      nominal: 0.0032
      range:
      - 0.0012
      - 0.0052
      deviation: 0.00225502236
      deviation_pct: 70.4694488
      in_range: false
    L_B:
      value: 0.324
      unit: m
      nominal: 0.324
      range:
      - 0.274
      - 0.374
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    l_B:
      value: 0.171640011
      unit: m
      nominal: 0.1411
      range:
      - 0.1211
      - 0.1611
      deviation: 0.0305400105
      deviation_pct: 21.6442314
      in_range: false
    l_BX:
      value: 0.0192487125
      unit: m
      nominal: 0.0227
      range:
      - 0.0167
      - 0.0287
      deviation: -0.00345128749
      deviation_pct: -15.2039097
      in_range: true
    R:
      value: 0.12
      unit: m
      nominal: 0.12
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
    eps:
      value: 0.3662
      unit: rad
      nominal: 0.3662
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
    foot_arc:
      value: 0.5
      unit: rad
      nominal: 0.3662
      range: null
      deviation: 0.1338
      deviation_pct: 36.5374113
      in_range: null
    k:
      value: 880.0
      unit: N*m/rad
      nominal: 880.0
      range:
      - 490.0
      - 1270.0
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    d:
      value: 26.0
      unit: N*m*s/rad
      nominal: 26.0
      range:
      - 16.0
      - 36.0
      deviation: 0.0
      deviation_pct: 0.0
      in_range: true
    knee_stop:
      value: 0.0174532925
      unit: rad
      nominal: 0.0174532925
      range: null
      deviation: 0.0
      deviation_pct: 0.0
      in_range: null
hip:
  M:
    value: 1.7023549
    unit: kg
    nominal: 2.839
    range: null
    deviation: -1.1366451
    deviation_pct: -40.0368122
    in_range: null
  I_H:
    value: 0.000897914501
    unit: kg*m^2
    nominal: 0.0
    range:
    - 0.0
    - 1.0
    deviation: 0.000897914501
    deviation_pct: null
    in_range: true
g:
  value: 9.81
  unit: m/s^2
convention:
  value: pair
  note: 'pair: a planar leg = both physical legs of a pair, M = the whole hip; physical_leg: half robot
    (masses and inertias halved, k and d per stop)'
total_mass:
  value: 3.71032514
  unit: kg
  note: the whole physical robot
  target: 3.7
  deviation: 0.0103251429
hip_com:
  value:
  - 0.0
  - 0.0
  - 0.0
  unit: m
  note: hip CoM in the hip frame; the planar model puts M on the hip axis
bom_sha256: 2c13c94cec11c0452a381d0d5248a769471194a74b45c8a9e318af3cec4fe8f0
