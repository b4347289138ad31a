"""The world layer: what acts on the vehicle and what it can know of itself.

Wind and turbulence (:mod:`.wind_base`, :mod:`.turbulence`, :mod:`.wind`), sensors and their
measurements (:mod:`.measurements`, :mod:`.sensors`), the navigation filter (:mod:`.navigation`),
the actuator (:mod:`.actuator`) and the faults injected between them (:mod:`.fault_types`,
:mod:`.fault_injector`, :mod:`.faults`). It imports only the model layer and the helpers.
"""
