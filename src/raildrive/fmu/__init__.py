"""The wheelset drive as an FMI co-simulation FMU (``raildrive fmu export``).

:mod:`.runtime` is what the FMU does (host inputs -> :class:`~raildrive.simulation.stepper.DriveStepper` ->
outputs), :mod:`.fmi2` and :mod:`.fmi3` wrap it for pythonfmu (FMI 2.0) and pythonfmu3 (FMI 3.0), :mod:`.export`
builds the ``.fmu`` file. The FMU holds Python sources only: the host needs Python with raildrive installed.
"""
