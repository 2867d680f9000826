"""What the material on the sieve does (issue 13): throw, transport and the bed's load on the frame.

The analysis's sieve motion (first-harmonic coefficients a, b of each point) is the input:

* :mod:`.deck`: how the machine stands (gravity in frame coordinates) and each point's motion split
  into the deck's normal and tangential parts; stroke, machine factor K and throw index Kv;
* :mod:`.throw`: method (a), the steady throw solution as CasADi expressions of the point's
  harmonic motion (lift-off phase, flight angle by a CasADi rootfinder, transport velocity);
* :mod:`.particle`: method (b), an event-driven simulation of one particle on the deck's periodic
  motion (stick, slide with Coulomb friction, flight, impact with restitution), valid in every regime;
* :mod:`.surface`: both methods over the sieve surface, the regime of each point, the aggregates;
* :mod:`.bed`: the material bed's first-harmonic force on the frame (added mass and damping) and
  the loaded machine's natural frequencies, steady motion and transport.
"""
