"""The assembled robot in 3D: its pose at a planar state (:mod:`~pipeline.assembly.pose`),
the gait's motions (:mod:`~pipeline.assembly.motion`), a glTF scene of the placed parts
(:mod:`~pipeline.assembly.scene`) and the 3D clearances along the gait
(:mod:`~pipeline.assembly.clearance`)."""
