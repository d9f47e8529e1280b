"""Fault schedules for `mission swarm`: parse, inject, measure what the swarm did
(docs/guides/hosts-and-faults.md#faults)."""

from mission.faults.schedule import ACTIONS, Fault, FaultError, check_schedule, parse_fault

__all__ = ["ACTIONS", "Fault", "FaultError", "check_schedule", "parse_fault"]
