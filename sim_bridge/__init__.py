"""JSBSim fixed-wing simulator behind the vehicle-side MAVLink endpoint (``--backend jsbsim``).

``sim_bridge.backend.JSBSimBackend`` is the physics backend; the inner loops live in
``lateral``, ``longitudinal`` and ``autopilot`` (pure functions), airframe facts in ``c172x``.
Importing this package does not import jsbsim; the backend module does.
"""
