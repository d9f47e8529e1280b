"""The ``px4`` profile of the vehicle endpoint: a PX4 fixed-wing (``docs/reference/px4.md``).

- :mod:`.facts` — custom-mode encoding, modes, COM_OBL_RC_ACT fallbacks, parameter defaults
- :mod:`.params` — PX4's parameter table and its INT32 wire encoding
- :mod:`.offboard` — the SET_ATTITUDE_TARGET mask rules, proof of life, our thrust model (pure)
- :mod:`.handlers` — PX4's message handlers and command table
- :mod:`.streams` — what it streams: WIND_COV (PX4's wind estimate) in place of ArduPilot's WIND
- :mod:`.endpoint` — ``Px4Endpoint``
"""
