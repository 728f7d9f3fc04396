"""The design report: typed inputs (:mod:`pipeline.report.inputs`), one module per section
(:mod:`pipeline.report.sections`), figures (:mod:`pipeline.report.plots`) and the jinja2
templates, rendered by :mod:`pipeline.report.render`."""
