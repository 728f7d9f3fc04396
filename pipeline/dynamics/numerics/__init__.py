"""Numerical tools of the dynamics, one of each: the integrators (:mod:`.dopri5`, explicit
Dormand–Prince 5(4); :mod:`.bdf`, variable-order NDF/BDF for stiff phases), with event
location, tapes and replays; the linear solver (:mod:`.lu`); the compilation of a template
over given callees (:mod:`.specialise`); stack scratch buffers (:mod:`.stack`)."""
