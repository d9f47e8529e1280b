"""Pre-flight plan: graph, roots, leader orbits, expected radii and rates, gains."""

from mission.plan.plan import Plan, VehiclePlan, build_plan, require_flyable

__all__ = ["Plan", "VehiclePlan", "build_plan", "require_flyable"]
