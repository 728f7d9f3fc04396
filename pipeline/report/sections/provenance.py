"""Section 10, provenance: digests of every input and of the pipeline's sources, package
versions and the report's settings (no clock, host or path: the same inputs give the
same report)."""

from __future__ import annotations

from pipeline.report.inputs import Provenance


def section(p: Provenance) -> dict:
    return {"inputs": [{"path": label, "sha256": sha} for label, sha in p.inputs],
            "pipeline_sha256": p.pipeline_sha256, "versions": dict(p.versions),
            "settings": [{"name": k, "value": v} for k, v in p.settings.items()]}
