"""PX4's manual-control (RC) loss and ground-station (data link) loss failsafes, pure, on
simulated seconds: NAV_RCL_ACT and NAV_DLL_ACT as commander flies them (PX4 v1.14+).

Sources (``PX4/PX4-Autopilot``):
- the loss conditions: RC lost after COM_RC_LOSS_T without manual control input
  (``commander_params.c`` COM_RC_LOSS_T); the GCS lost once a HEARTBEAT of type MAV_TYPE_GCS
  was heard and none came for COM_DL_LOSS_T (``src/modules/commander/Commander.cpp``
  ``Commander::dataLinkCheck``: the timer counts only from the first GCS heartbeat,
  ``_datalink_last_heartbeat_gcs != 0``; "Connection to ground station lost", "GCS connection
  regained"; ``mavlink_receiver.cpp`` ``handle_message_heartbeat`` sets ``heartbeat_type_gcs``
  only for MAV_TYPE_GCS, so a companion computer's heartbeats do not count);
- whether they act: ``src/modules/commander/failsafe/failsafe.cpp`` ``Failsafe::checkStateAndMode``:
  RC loss unless COM_RC_IN_MODE is 4 (stick input disabled), the user's mode is excepted by
  COM_RCL_EXCEPT, or RC was already lost when the vehicle armed; data-link loss only when
  NAV_DLL_ACT is not 0, the vehicle is armed and the mode is not excepted by COM_DLL_EXCEPT;
  ``Failsafe::isFailsafeIgnored`` (bit 0 Mission, bit 1 Hold and the other auto modes, bit 2
  Offboard);
- what they do: ``Failsafe::fromNavDllOrRclActParam``: 1 Hold, 2 Return, 3 Land, 5 Terminate,
  6 Disarm, cleared on a mode change (``ClearCondition::OnModeChangeOrDisarm``);
- when: ``failsafe/framework.cpp`` ``FailsafeBase::update``/``checkFailsafe``: an action the user
  may take over from is delayed by COM_FAIL_ACT_T, in Hold meanwhile; a condition that clears
  before its action is taken leaves no action and the user's mode is flown again; once taken,
  the action stays (the link coming back does not undo it) until the user changes the mode.

Land, Terminate and Disarm need a ground our airborne-only vehicle does not have: those values
are refused (:data:`FLOWN`). The endpoint acts on the :class:`Decision` results.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# commander_params.c NAV_DLL_ACT / NAV_RCL_ACT values (gcs_connection_loss_failsafe_mode).
ACT_DISABLED, ACT_HOLD, ACT_RTL, ACT_LAND, ACT_TERMINATE, ACT_DISARM = 0, 1, 2, 3, 5, 6
FLOWN: dict[int, str] = {ACT_HOLD: "AUTO.LOITER", ACT_RTL: "AUTO.RTL"}  # the action's PX4 mode
SEVERITY = {ACT_HOLD: 1, ACT_RTL: 2}  # framework.h Action order: Hold < RTL (the worse one wins)
# COM_RCL_EXCEPT / COM_DLL_EXCEPT bits (failsafe.cpp LinkLossExceptionBits).
EXCEPT_MISSION, EXCEPT_AUTO, EXCEPT_OFFBOARD = 1, 2, 4
RC_IN_DISABLED = 4  # COM_RC_IN_MODE 4: stick input disabled, no RC-loss failsafe
RC, GCS = "rc", "gcs"
_EXCEPT_PARAM = {RC: "COM_RCL_EXCEPT", GCS: "COM_DLL_EXCEPT"}
_ACT_PARAM = {RC: "NAV_RCL_ACT", GCS: "NAV_DLL_ACT"}
_WORDS = {RC: "manual control loss", GCS: "GCS connection loss"}


def ignored(mode: str, exceptions: int) -> bool:
    """failsafe.cpp ``isFailsafeIgnored``: is a link loss in the user's ``mode`` excepted?"""
    if mode in ("AUTO.LOITER", "AUTO.RTL"):
        return bool(exceptions & EXCEPT_AUTO)
    if mode == "OFFBOARD":
        return bool(exceptions & EXCEPT_OFFBOARD)
    return False


@dataclass(frozen=True)
class Decision:
    """What the endpoint does now: enter ``mode`` (None: stay) and say ``text`` at ``severity``
    ("critical", "warning" or "info"); ``reason`` is the mode change's reason."""

    mode: str | None
    text: str
    severity: str = "critical"
    reason: str = "failsafe"
    cause: str | None = None


@dataclass
class _Active:
    cause: str
    action: int
    since_s: float
    activated: bool = False


@dataclass
class Px4Failsafes:
    """The two links' state and the failsafe they raise. Feed it :meth:`rc` (the RC link's
    health), :meth:`gcs_heartbeat` (a HEARTBEAT of type GCS), :meth:`user_mode_change` (a mode
    the user chose) and call :meth:`update` after each physics step."""

    rc_ok: bool = True
    rc_valid_s: float = 0.0
    rc_lost: bool = False  # failsafe_flags.manual_control_signal_lost
    rc_lost_at_arming: bool = False
    gcs_seen_s: float | None = None  # no GCS heard yet: never lost (dataLinkCheck)
    gcs_lost: bool = False  # vehicle_status.gcs_connection_lost
    user_mode: str | None = None  # the mode the user chose before the failsafe
    active: list[_Active] = field(default_factory=list)
    _was_armed: bool = False

    @property
    def any(self) -> bool:
        """A failsafe action is pending or taken (HEARTBEAT system_status CRITICAL)."""
        return bool(self.active)

    def rc(self, ok: bool, now_s: float) -> None:
        if ok:
            self.rc_valid_s = now_s
        self.rc_ok = bool(ok)

    def gcs_heartbeat(self, now_s: float) -> None:
        self.gcs_seen_s = now_s

    def user_mode_change(self) -> None:
        """The user chose a mode: framework.cpp removes the OnModeChangeOrDisarm actions."""
        self.active.clear()
        self.user_mode = None

    def update(self, now_s: float, params, mode: str, armed: bool) -> list[Decision]:
        out = self._links(now_s, params)
        if armed and not self._was_armed:
            self.rc_lost_at_arming = self.rc_lost  # failsafe.cpp updateArmingState
        elif not armed:
            self.rc_lost_at_arming = self.rc_lost
            self.user_mode_change()  # disarming removes the actions too (OnModeChangeOrDisarm)
        self._was_armed = armed
        if not self.rc_lost:
            self.rc_lost_at_arming = False
        intended = self.user_mode or mode
        for cause, lost in ((RC, self.rc_lost), (GCS, self.gcs_lost)):
            out += self._check(cause, lost and self._acts(cause, params, intended, armed), now_s, params, mode)
        return out + self._delays(now_s, params)

    # --- the links ----------------------------------------------------------------------------
    def _links(self, now_s: float, params) -> list[Decision]:
        out = []
        if self.rc_ok:
            self.rc_valid_s = now_s
        rc_lost = not self.rc_ok and now_s - self.rc_valid_s > params["COM_RC_LOSS_T"]
        if rc_lost != self.rc_lost:
            self.rc_lost = rc_lost
            text = "Manual control lost" if rc_lost else "Manual control regained"
            out.append(Decision(None, text, "critical" if rc_lost else "info"))
        seen = self.gcs_seen_s
        gcs_lost = seen is not None and now_s - seen > params["COM_DL_LOSS_T"]
        if gcs_lost != self.gcs_lost:
            self.gcs_lost = gcs_lost
            text = "Connection to ground station lost" if gcs_lost else "GCS connection regained"
            out.append(Decision(None, text, "warning" if gcs_lost else "info"))
        return out

    def _acts(self, cause: str, params, mode: str, armed: bool) -> bool:
        """checkStateAndMode: does a loss of ``cause`` raise its failsafe in the user's ``mode``?"""
        if ignored(mode, int(params[_EXCEPT_PARAM[cause]])):
            return False
        if cause == RC:
            return int(params["COM_RC_IN_MODE"]) != RC_IN_DISABLED and not self.rc_lost_at_arming
        return int(params["NAV_DLL_ACT"]) != ACT_DISABLED and armed

    # --- the failsafe -------------------------------------------------------------------------
    def _check(self, cause: str, failing: bool, now_s: float, params, mode: str) -> list[Decision]:
        """framework.cpp checkFailsafe for one cause: a new failure adds its action; a failure
        that clears before its action was taken removes it."""
        mine = next((a for a in self.active if a.cause == cause), None)
        if failing and mine is None:
            action = int(params[_ACT_PARAM[cause]])
            if action not in FLOWN:
                return []
            if not self.active:
                self.user_mode = mode
            self.active.append(_Active(cause, action, now_s))
            delay = params["COM_FAIL_ACT_T"]
            if delay > 0 and action != ACT_HOLD:
                text = f"Failsafe activated: {_WORDS[cause]}, Hold for {delay:g} s"
                return [Decision("AUTO.LOITER", text, cause=cause)]
            return self._take(now_s, params)
        if not failing and mine is not None and not mine.activated:
            self.active.remove(mine)
            if not self.active and self.user_mode is not None:
                back, self.user_mode = self.user_mode, None
                return [Decision(back, f"Failsafe cleared: {_WORDS[cause]}", "info", "failsafe_cleared", cause)]
        return []

    def _delays(self, now_s: float, params) -> list[Decision]:
        due = [a for a in self.active if not a.activated and now_s - a.since_s >= params["COM_FAIL_ACT_T"]]
        return self._take(now_s, params) if due else []

    def _take(self, now_s: float, params) -> list[Decision]:
        """Take the worst action whose delay is over (framework.cpp: the selected action)."""
        delay = params["COM_FAIL_ACT_T"]
        ready = [a for a in self.active if a.action == ACT_HOLD or now_s - a.since_s >= delay or delay <= 0]
        if not ready:
            return []
        worst = max(ready, key=lambda a: SEVERITY[a.action])
        for a in ready:
            a.activated = True
        words = "Hold" if worst.action == ACT_HOLD else "Return"
        return [Decision(FLOWN[worst.action], f"Failsafe: {_WORDS[worst.cause]}, {words}", cause=worst.cause)]
