"""`mission swarm`: the whole swarm on one machine (bus, vehicles, agents as processes)."""
