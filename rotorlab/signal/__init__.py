"""rotorlab.signal: order tracking of recordings (docs/order-tracking.md).

Modules (import what you need; nothing heavy is imported here):

* :mod:`~rotorlab.signal.keyphasor` -- pulse cleaning (missed/doubled/jitter/gaps), speed traces,
  pulses from a speed channel, tacho-less 1X speed;
* :mod:`~rotorlab.signal.segment` -- dwell/ramp segmentation with a settling criterion;
* :mod:`~rotorlab.signal.orders` -- synchronous least-squares orders over whole revolutions;
* :mod:`~rotorlab.signal.angle` -- computed order tracking for ramps;
* :mod:`~rotorlab.signal.vkf` -- Vold-Kalman order filter;
* :mod:`~rotorlab.signal.nonsync`, :mod:`~rotorlab.signal.flags` -- non-synchronous content, flags;
* :mod:`~rotorlab.signal.orbit` -- orbits, full spectrum, waterfall;
* :mod:`~rotorlab.signal.track` -- the driver ``track(recording, ...) -> MeasuredTrack``, its steps in
  :mod:`~rotorlab.signal.reference`, :mod:`~rotorlab.signal.dwell`, :mod:`~rotorlab.signal.ramp`,
  :mod:`~rotorlab.signal.pairs`, :mod:`~rotorlab.signal.readahead` (options: :mod:`~rotorlab.signal.options`)
  (:mod:`~rotorlab.signal.measured`).
"""
