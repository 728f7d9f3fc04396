# Design targets. Parameters: names and SI units of pipeline/model.py; nominal, range and
# step of each stability map from thesis Table 3-2 (FACTS section 2; l_BX range corrected
# to the symmetric [0.0167, 0.0287]). M, R, eps are not swept (no range).
parameters:
  M:    {unit: kg, nominal: 2.839}
  I_H:  {unit: kg*m^2, nominal: 0.0, range: [0.0, 1.0], step: 0.05}
  m_U:  {unit: kg, nominal: 0.42, range: [0.32, 0.52], step: 0.005}
  I_U:  {unit: kg*m^2, nominal: 0.0028, range: [0.0015, 0.0078], step: 0.00025}
  # Lengths are set by the printed geometry and the shaft cuts, known to about +-1 mm: they
  # must keep 3 mm (3x that tolerance), not 10 % of the +-50 mm sweep.
  L_U:  {unit: m, nominal: 0.2760, range: [0.226, 0.326], step: 0.0025, margin: 0.003}
  l_U:  {unit: m, nominal: 0.12, range: [0.10, 0.14], step: 0.001}
  k:    {unit: N*m/rad, nominal: 880, range: [490, 1270], step: 19.5}
  d:    {unit: N*m*s/rad, nominal: 26, range: [16, 36], step: 0.5}
  m_B:  {unit: kg, nominal: 0.26, range: [0.1804, 0.3404], step: 0.004}
  I_B:  {unit: kg*m^2, nominal: 0.0032, range: [0.0012, 0.0052], step: 0.0001}
  L_B:  {unit: m, nominal: 0.3240, range: [0.274, 0.374], step: 0.0025, margin: 0.003}
  l_B:  {unit: m, nominal: 0.1411, range: [0.1211, 0.1611], step: 0.001}
  l_BX: {unit: m, nominal: 0.0227, range: [0.0167, 0.0287], step: 0.0003}
  R:    {unit: m, nominal: 0.12}
  eps:  {unit: rad, nominal: 0.3662}
# The margin a design value must keep from the edge of its stable interval in each map,
# as a fraction of the map's range (a parameter may override it with `margin`, SI units).
margin_fraction_of_range: 0.10
# Incline interval [gentlest, steepest] (deg, downhill negative) the design must walk on
# (a stable period-one gait of the planar model with the physical, unilateral heel strike
# and the printed foot arc): our choice, inside the Adams result (walks -0.9 ... -4.7 deg,
# steady to about -3.5 deg, FACTS section 5). The default design walks stably on about
# -0.9 ... -4.9 deg (README, docs/kneed_model.md); the Table 3-2 nominal with the printed
# arc on -0.8 ... -4.5 deg.
walk_incline_deg: [-2.5, -3.5]
# Incline axis of the stability maps (deg): the thesis does not state it; 0 ... -6 deg
# covers all its ramps (-0.9 ... -5 deg).
map_incline_deg: {start: 0.0, stop: -6.0, step: -0.1}
fall_load_factor: 3              # peak fall load = 3 x weight (thesis section 4.10.2)
stress_safety_factor: 2          # required strength / peak von Mises stress (our choice)
total_mass_kg: 3.7               # the as-built robot (thesis section 4.10.2)
# The least acceptable probability that the robot as printed and assembled walks on every
# required incline, under the tolerances of bom/tolerances.yaml (`pdw robust`; `pdw check`
# fails when the whole 95 % interval lies below it). Our choice: nine builds in ten.
min_walk_probability: 0.9
# The least 3D clearances along the design's planar gait on the required inclines
# (pipeline.assembly.clearance; our choices). Between any part of the inner legs and any
# part of the outer legs: 2 mm (print tolerance, bearing play and a little lateral
# wobble). The swing shank's lowest point above the slope at mid-swing (between the
# highest points after lift-off and before heel strike): 3 mm (a flat floor's unevenness
# and the +-1 mm leg-length tolerance). The default design gives 5.65 mm and 7.0 mm
# (at -2.5 deg, the gentlest required incline).
min_leg_clearance_mm: 2
min_foot_ground_clearance_mm: 3
