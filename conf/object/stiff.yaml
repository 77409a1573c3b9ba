# A stiff object: every sub-millimetre tracking ripple becomes force ripple (MODEL §3).
name: stiff
k_e: 5000.0  # [N/m]
