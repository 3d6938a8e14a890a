"""The virtual test rig: time-domain run-ups of periodic rotor models into recordings.

``rotorlab.rig.simulate(model, schedule, seed=..., out=...) -> Recording`` integrates the
model in the fixed frame along a speed schedule (dwells, ramps, pauses, coast-downs) with
the rig's imperfections (probe noise, quantisation, range, bandwidth, runout, keyphasor
jitter/dropouts) and a stopper. See docs/rig.md.
"""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes

__all__ = [
    "KeyphasorModel",
    "RunoutOrder",
    "Schedule",
    "ScheduleError",
    "SensorModel",
    "Stopper",
    "load_schedule",
    "schedule_from_dict",
    "simulate",
]

_LAZY = {
    "simulate": "rotorlab.rig.simulation:simulate",
    "Schedule": "rotorlab.rig.schedule:Schedule",
    "load_schedule": "rotorlab.rig.schedule:load_schedule",
    "schedule_from_dict": "rotorlab.rig.schedule:schedule_from_dict",
    "ScheduleError": "rotorlab.rig.schedule:ScheduleError",
    "SensorModel": "rotorlab.rig.sensors:SensorModel",
    "KeyphasorModel": "rotorlab.rig.sensors:KeyphasorModel",
    "RunoutOrder": "rotorlab.rig.sensors:RunoutOrder",
    "Stopper": "rotorlab.rig.stopper:Stopper",
}

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
