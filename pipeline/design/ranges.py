"""Which design parameters lie outside the Table 3-2 range they are required to keep.

Table 3-2's ranges are the thesis's sweep ranges around its nominal, not requirements:
``generated/params.yaml`` and the report show every parameter's deviation from the
nominal, but a design is held to a range only for the parameters ``bom/targets.yaml``
lists in ``in_range_required`` (none by default).
"""

from __future__ import annotations

from pipeline.design.bom.types import Targets
from pipeline.model import LEG_NAMES, PlanarWalker


def range_violations(walker: PlanarWalker, targets: Targets) -> list[str]:
    """One message per required parameter value outside its range (``[]``: none).

    Parameters
    ----------
    walker : the design's planar walker (SI); a leg parameter is checked on both legs
        (``outer.m_U``, ``inner.m_U``), a hip parameter once (``M``, ``I_H``).
    targets : the design targets; ``targets.in_range_required`` names the parameters
        (each with a range in ``targets.parameters``, as the BOM loader ensures).
    """
    flat = walker.to_flat()
    out = []
    for name in targets.in_range_required:
        t = targets.parameters[name]
        lo, hi = t.range
        legs = [f"{leg}.{name}" for leg in LEG_NAMES]
        keys = legs if legs[0] in flat else [name]
        for key in keys:
            value = flat[key]
            if not lo <= value <= hi:
                out.append(f"{key} = {value:.6g} {t.unit} is outside its required range "
                           f"[{lo:.6g}, {hi:.6g}] {t.unit} (bom/targets.yaml in_range_required)")
    return out


__all__ = ["range_violations"]
