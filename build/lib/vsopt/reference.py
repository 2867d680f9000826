"""Reference values for the paper's separator, as given in issue #2, kept as printed.

At beta = 0 with the paper's parameters (section 5) and the drive of section 6.2.
The tests check vsopt against these to the digits given; the report shows them.
"""

#: Undamped natural frequencies, Hz, ascending.
NATURAL_FREQUENCIES_HZ = ("3.307", "17.51", "19.48", "36.55", "41.33", "65.30")

#: Steady amplitudes (first harmonic) in display units: coordinate -> (value, unit).
STEADY_AMPLITUDE = {"y": ("1.30", "mm"), "psi": ("0.53", "mrad")}
