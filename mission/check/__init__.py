"""Pre-flight check: what the paper's theory assumes, verified for one scenario."""

from mission.check.preflight import Finding, run_checks

__all__ = ["Finding", "run_checks"]
