"""The feature record's units and the one tolerance that gives its ``w_c`` a meaning (the protocol's).

protocol/PROTOCOL.md ("Feature record") defines a feature on the wire; these are its numbers, defined
once on the host: the scan file converts records with them (``scanfile.Feature.from_record``) and
the method's range model reads the constant-range tolerance (``method.fuzzify``), neither of them
from the firmware. The board cannot import host code, so its edge detector (firmware/edges.py)
carries the same numbers as literals, as it carries the wire's layouts; a test checks them equal
(tests/test_firmware_edges_vectors.py).
"""

#: theta_cdeg / THETA_PER_DEG = degrees (0.01° units, 0..35999).
THETA_PER_DEG = 100
#: g_q8, i_l_q8, i_r_q8 / Q8_ONE = σ units (g: σ of the low-passed profile per degree).
Q8_ONE = 256
#: wc/wm/wsl/wsr_ddeg / W_PER_DEG = degrees (0.1° units).
W_PER_DEG = 10

#: A feature's region of constant range (w_c, w_m): the sonar samples next to the feature's own,
#: r̂, that stay within max(RCD_TOL_MM, RCD_TOL_PERMILLE ‰ of r̂) of it. 60 mm is ~4 σ of the
#: sonar's range noise at 2 m, 4 % covers the noise growing with range; chosen with the edge
#: detector's other defaults on homing results (the figures beside them in firmware/edges.py).
RCD_TOL_MM = 60
RCD_TOL_PERMILLE = 40
