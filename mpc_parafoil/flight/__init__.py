"""The flight layer: the closed loop and the guided drop.

:mod:`.loop` flies an autopilot against a plant (``fly``), :mod:`.flightlog` records it as a
:class:`~mpc_parafoil.flight.flightlog.FlightLog` with its metrics, :mod:`.autopilot` joins
guidance and a controller, :mod:`.drop` is the default scenario end to end and
:mod:`.settings_file` its TOML settings. It imports guidance, control and everything below.
"""
