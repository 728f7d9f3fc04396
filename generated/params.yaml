# Planar walker parameters of the design in bom/, derived by `pdw parts` (do not edit:
# generated). SI units. Per leg: thigh (U) and shank+foot (B) mass, inertia about the
# segment CoM (sagittal axis), length, CoM offset along (l) and across (l_X, forward) the
# segment axis; R, eps: foot; k, d, knee_stop: knee stop. nominal/range: Table 3-2
# (bom/targets.yaml); deviation = value - nominal. Read with
# pipeline.model.PlanarWalker.from_params_dict.
legs:
  outer:
    m_U:
      value: 0.64781758
      unit: kg
      nominal: 0.42
      range:
      - 0.32
      - 0.52
      deviation: 0.22781758
      deviation_pct: 54.242281
      in_range: false
    I_U:
      value: 0.00524922141
      unit: kg*m^2
      nominal: 0.0028
      range:
      - 0.0015
      - 0.0078
      deviation: 0.00244922141
      deviation_pct: 87.4721933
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
      value: 0.126524616
      unit: m
      nominal: 0.12
      range:
      - 0.1
      - 0.14
      deviation: 0.00652461629
      deviation_pct: 5.43718024
      in_range: true
    l_UX:
      value: 0.000312386342
      unit: m
      nominal: 0.0
      range: null
      deviation: 0.000312386342
      deviation_pct: null
      in_range: null
    m_B:
      value: 0.344408049
      unit: kg
      nominal: 0.26
      range:
      - 0.1804
      - 0.3404
      deviation: 0.0844080489
      deviation_pct: 32.4646342
      in_range: false
    I_B:
      value: 0.00542883301
      unit: kg*m^2
      nominal: 0.0032
      range:
      - 0.0012
      - 0.0052
      deviation: 0.00222883301
      deviation_pct: 69.6510317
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
      value: 0.160402233
      unit: m
      nominal: 0.1411
      range:
      - 0.1211
      - 0.1611
      deviation: 0.0193022331
      deviation_pct: 13.679825
      in_range: true
    l_BX:
      value: 0.0191743347
      unit: m
      nominal: 0.0227
      range:
      - 0.0167
      - 0.0287
      deviation: -0.00352566529
      deviation_pct: -15.5315652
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
      value: 0.647112926
      unit: kg
      nominal: 0.42
      range:
      - 0.32
      - 0.52
      deviation: 0.227112926
      deviation_pct: 54.0745061
      in_range: false
    I_U:
      value: 0.00450471301
      unit: kg*m^2
      nominal: 0.0028
      range:
      - 0.0015
      - 0.0078
      deviation: 0.00170471301
      deviation_pct: 60.8826074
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
      value: 0.133648223
      unit: m
      nominal: 0.12
      range:
      - 0.1
      - 0.14
      deviation: 0.0136482232
      deviation_pct: 11.3735193
      in_range: true
    l_UX:
      value: 0.000280959075
      unit: m
      nominal: 0.0
      range: null
      deviation: 0.000280959075
      deviation_pct: null
      in_range: null
    m_B:
      value: 0.358328591
      unit: kg
      nominal: 0.26
      range:
      - 0.1804
      - 0.3404
      deviation: 0.098328591
      deviation_pct: 37.8186889
      in_range: false
    I_B:
      value: 0.00566711752
      unit: kg*m^2
      nominal: 0.0032
      range:
      - 0.0012
      - 0.0052
      deviation: 0.00246711752
      deviation_pct: 77.0974224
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
      value: 0.168994507
      unit: m
      nominal: 0.1411
      range:
      - 0.1211
      - 0.1611
      deviation: 0.0278945066
      deviation_pct: 19.7693172
      in_range: false
    l_BX:
      value: 0.0190424861
      unit: m
      nominal: 0.0227
      range:
      - 0.0167
      - 0.0287
      deviation: -0.00365751392
      deviation_pct: -16.1123961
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
    value: 0.0020224815
    unit: kg*m^2
    nominal: 0.0
    range:
    - 0.0
    - 1.0
    deviation: 0.0020224815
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
  value: 3.70002205
  unit: kg
  note: the whole physical robot
  target: 3.7
  deviation: 2.20488819e-05
hip_com:
  value:
  - 0.0
  - 0.0
  - 0.0
  unit: m
  note: hip CoM in the hip frame; the planar model puts M on the hip axis
bom_sha256: b1bf9c0b13e6e24b6f35eb2c2bd8882e317c0fdbbf9906c6743affda6c18e56e
