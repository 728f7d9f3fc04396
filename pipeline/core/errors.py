"""The project's own error types. The CLI turns each into a message and a non-zero exit."""


class PdwError(Exception):
    """Base of every error the pipeline reports to a user (exit code 2)."""


class ValidationError(PdwError):
    """One or more problems in the input files; ``problems`` holds one message each."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class GeometryError(PdwError):
    """A part generator produced an empty, non-manifold or self-intersecting solid."""
