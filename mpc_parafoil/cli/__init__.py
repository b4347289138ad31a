"""The command line: :mod:`.parser` (``mpc-parafoil``'s parser and ``main``), the library calls
behind its subcommands (:mod:`.commands`, :mod:`.identify`, :mod:`.maneuver`).
"""
