"""Pure guidance maths (numpy only, no I/O), shared by the live agent and the batch simulator.

Every function here is elementwise over arrays of any common shape ``(…)``: one aircraft is a
scalar call, N aircraft (or N x S Monte Carlo vehicles) the same call on arrays. They use only
numpy ufuncs and arithmetic, so numba can also compile the very same source for the fused
simulator kernel (``mission.sim.numba_engine``).
"""
