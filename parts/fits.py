"""Sizes of the bought parts the printed parts take, and the fits chosen for them (mm).

Fits are nominal geometry (the CAD hole); FDM holes print ~0.1-0.2 mm undersize, so a
+0.1 mm bearing seat ends up a snug/light press fit and a +0.2 mm shaft bore a slip fit.
"""

from enum import Enum

SHAFT_CLEARANCE_MM = 0.2          # Ø4/Ø6 steel shafts in printed bores: slip fit, clamped by hubs/collars
SHAFT_PASSAGE_CLEARANCE_MM = 0.5  # a rotating shaft passing between two bearing seats touches no plastic
BEARING_SEAT_ALLOWANCE_MM = 0.1   # bearing OD seat: +0.1 mm (light press after FDM shrinkage)
FLANGE_ALLOWANCE_MM = 0.4         # flange counterbore diameter allowance
FLANGE_DEPTH_ALLOWANCE_MM = 0.1   # flange counterbore depth allowance
KNEE_SHAFT_PRESS_MM = -0.1        # Ø4 knee shaft pressed into the shank piece (bore 3.9 mm)

# 604ZZ: 4 x 12 x 4 mm; MF126ZZ: 6 x 12 x 4 mm, flange Ø13.6 x 0.6 mm
B604_BORE_MM, B604_OD_MM, B604_WIDTH_MM = 4.0, 12.0, 4.0
MF126_BORE_MM, MF126_OD_MM, MF126_WIDTH_MM = 6.0, 12.0, 4.0
MF126_FLANGE_D_MM, MF126_FLANGE_T_MM = 13.6, 0.6

M3_D_MM, M3_CLEARANCE_MM = 3.0, 3.4
M25_D_MM, M25_CLEARANCE_MM = 2.5, 2.9
M3_NUT_AF_MM, M3_NUT_T_MM = 5.5, 2.4
M25_NUT_AF_MM, M25_NUT_T_MM = 5.0, 2.0
NUT_TRAP_CLEARANCE_MM = 0.2       # added to nut across-flats and thickness

# 6 mm shaft hub (4 x M3 on a 16 mm bolt circle, pattern at 45 deg to the part axes: chosen)
HUB_BOLT_CIRCLE_MM = 16.0
HUB_OD_MM = 16.0                  # the hub's flange (bought.yaml hub_6mm)
SPOT_FACE_ALLOWANCE_MM = 1.0      # spot face diameter = hub flange + this
HUB_SCREW_DEPTH_MM = 10.0         # M3x10 screws into the printed part
CF_TUBE_OD_MM = 12.7

MIN_WALL_MM = 0.8                 # two 0.4 mm perimeters


class FitKind(Enum):
    """A declared fit between an inner part (a bought cylinder or tube: a shaft, a bearing's
    outer ring) and the part around it. Its allowed diametral clearance is
    :data:`FIT_CLEARANCE_MM`; a negative clearance is an interference (a press)."""

    SLIP = "slip"                   # steel shaft in a printed bore, clamped by hubs/collars
    PASSAGE = "passage"             # a rotating shaft passing through plastic: must not touch
    PRESS = "press"                 # shaft pressed into a printed bore
    BEARING_SEAT = "bearing_seat"   # bearing outer ring in its printed seat
    LINE_TO_LINE = "line_to_line"   # shaft in a bought part's bore of its own diameter


# Allowed diametral clearance (bore − inner diameter, mm) of each fit as modelled: the CAD
# nominal of the constants above with the band a printed hole's size scatter allows
# (FDM holes print 0.1-0.2 mm under; see the module docstring).
FIT_CLEARANCE_MM: dict[FitKind, tuple[float, float]] = {
    FitKind.SLIP: (SHAFT_CLEARANCE_MM - 0.15, SHAFT_CLEARANCE_MM + 0.15),
    FitKind.PASSAGE: (SHAFT_PASSAGE_CLEARANCE_MM - 0.2, float("inf")),
    FitKind.PRESS: (KNEE_SHAFT_PRESS_MM - 0.1, 0.0),
    FitKind.BEARING_SEAT: (BEARING_SEAT_ALLOWANCE_MM - 0.1, BEARING_SEAT_ALLOWANCE_MM + 0.1),
    FitKind.LINE_TO_LINE: (-0.02, 0.02),
}
